//! Choosing a contour reader by content rather than by file name.

/// A contour input format that [`sniff_contour_format`] can recognise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ContourFormat {
    /// `strata-contours/1` JSON.
    Json,
    /// A DICOM file (Part 10: 128-byte preamble, then `DICM`), expected to be an RTSTRUCT.
    Dicom,
}

/// Bytes of file start that [`sniff_contour_format`] needs to see to recognise DICOM.
pub const SNIFF_BYTES: usize = 132;

/// Offset of the `DICM` magic in a DICOM Part 10 file (after the preamble).
const DICOM_MAGIC_OFFSET: usize = 128;

/// Guesses the format from the first bytes of a file (pass at least [`SNIFF_BYTES`] when the
/// file is that long): DICOM when `DICM` stands at offset 128, JSON when the first byte that is
/// not ASCII white space (after an optional UTF-8 byte-order mark) is `{`, otherwise `None`.
pub fn sniff_contour_format(bytes_prefix: &[u8]) -> Option<ContourFormat> {
    if bytes_prefix.get(DICOM_MAGIC_OFFSET..DICOM_MAGIC_OFFSET + 4) == Some(b"DICM") {
        return Some(ContourFormat::Dicom);
    }
    let text = bytes_prefix
        .strip_prefix(b"\xEF\xBB\xBF")
        .unwrap_or(bytes_prefix);
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Some(ContourFormat::Json),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffing_recognises_dicom_and_json_only() {
        let mut dicom = vec![0u8; 128];
        dicom.extend_from_slice(b"DICM\x02\x00");
        assert_eq!(sniff_contour_format(&dicom), Some(ContourFormat::Dicom));
        // A preamble full of '{' is still DICOM.
        let mut braces = vec![b'{'; 128];
        braces.extend_from_slice(b"DICM");
        assert_eq!(sniff_contour_format(&braces), Some(ContourFormat::Dicom));
        assert_eq!(
            sniff_contour_format(b" \n\t{\"format\": 1}"),
            Some(ContourFormat::Json)
        );
        assert_eq!(
            sniff_contour_format(b"\xEF\xBB\xBF{}"),
            Some(ContourFormat::Json)
        );
        assert_eq!(sniff_contour_format(b""), None);
        assert_eq!(sniff_contour_format(b"   "), None);
        assert_eq!(sniff_contour_format(b"[1, 2]"), None);
        assert_eq!(sniff_contour_format(&dicom[..130]), None);
    }
}
