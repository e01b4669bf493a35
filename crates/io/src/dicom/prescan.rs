//! A structural pre-scan of DICOM bytes, run before dicom-rs parses them.
//!
//! dicom-rs allocates (and zero-fills) an element's declared length before reading it, so a
//! corrupt length field of 4 GB in a 2 kB file costs gigabytes of memory and seconds of time
//! before the read fails; and it builds nested sequences recursively, so absurd nesting could
//! exhaust the stack. This walk follows the element structure (meta group in explicit VR little
//! endian, then the data set in its transfer syntax, into sequences and items) and refuses the
//! input when a declared length exceeds the bytes that remain or sequences nest deeper than
//! [`MAX_NESTING`]. Anything else it does not understand it leaves to dicom-rs, whose errors
//! are then reported as they are.

use dicom_core::dictionary::{DataDictionary, DataDictionaryEntry};
use dicom_core::{Tag, VR};
use dicom_dictionary_std::{StandardDataDictionary, uids};

/// Deepest accepted nesting of sequences and items. RTSTRUCT files nest about four levels.
pub(super) const MAX_NESTING: usize = 64;

/// Bytes before the scanned data (preamble and `DICM`), for offsets in messages.
const SCAN_START: usize = 132;
/// The retired big-endian transfer syntax (dicom-rs still reads it).
const EXPLICIT_VR_BIG_ENDIAN: &str = "1.2.840.10008.1.2.2";
const UNDEFINED_LENGTH: u32 = u32::MAX;
const META_GROUP_LENGTH: (u16, u16) = (0x0002, 0x0000);
const PIXEL_DATA: (u16, u16) = (0x7FE0, 0x0010);
const TRANSFER_SYNTAX_UID: (u16, u16) = (0x0002, 0x0010);
const DELIMITER_GROUP: u16 = 0xFFFE;
const ITEM: u16 = 0xE000;
const ITEM_DELIMITER: u16 = 0xE00D;
const SEQUENCE_DELIMITER: u16 = 0xE0DD;

/// What an open container holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Container {
    /// A sequence, or an item of one: its contents are elements and items.
    Elements,
    /// Encapsulated pixel data: its items are raw fragments.
    Encapsulated,
}

/// Checks the bytes after the `DICM` magic. `Err` says why the input is refused.
pub(super) fn prescan(data: &[u8]) -> Result<(), String> {
    let mut scan = Scan {
        data,
        pos: 0,
        explicit_vr: true,
        big_endian: false,
        open: Vec::new(),
    };
    // dicom-rs reads the meta group as File Meta Information Group Length (0002,0000) says,
    // whatever the tags inside; the data set starts right after.
    let Some(group_length) = scan.meta_group_length() else {
        return Ok(());
    };
    let meta_end = scan.pos.saturating_add(group_length as usize);
    let mut transfer_syntax = String::new();
    while scan.pos < meta_end {
        let Some(tag) = scan.peek_tag() else {
            return Ok(());
        };
        let Some((length, value_start)) = scan.header_in_meta(tag) else {
            return Ok(());
        };
        scan.check_fits(length, value_start, tag)?;
        if length == UNDEFINED_LENGTH {
            // Not allowed in the meta group; dicom-rs refuses it.
            return Ok(());
        }
        let value_end = value_start + length as usize;
        if tag == TRANSFER_SYNTAX_UID {
            transfer_syntax = String::from_utf8_lossy(&data[value_start..value_end]).into_owned();
        }
        scan.pos = value_end;
    }
    match transfer_syntax.trim_matches(|c: char| c == '\0' || c == ' ') {
        uids::IMPLICIT_VR_LITTLE_ENDIAN => scan.explicit_vr = false,
        EXPLICIT_VR_BIG_ENDIAN => scan.big_endian = true,
        // Deflated data sets are compressed: their lengths are not visible here.
        uids::DEFLATED_EXPLICIT_VR_LITTLE_ENDIAN => return Ok(()),
        // Every other transfer syntax encodes the data set in explicit VR little endian.
        _ => {}
    }
    scan.data_set()
}

struct Scan<'a> {
    data: &'a [u8],
    pos: usize,
    explicit_vr: bool,
    big_endian: bool,
    /// Open containers: kind and end offset (`None` for undefined length, closed by a
    /// delimiter).
    open: Vec<(Container, Option<usize>)>,
}

impl Scan<'_> {
    fn u16_at(&self, at: usize) -> Option<u16> {
        let bytes: [u8; 2] = self.data.get(at..at.checked_add(2)?)?.try_into().ok()?;
        Some(if self.big_endian {
            u16::from_be_bytes(bytes)
        } else {
            u16::from_le_bytes(bytes)
        })
    }

    fn u32_at(&self, at: usize) -> Option<u32> {
        let bytes: [u8; 4] = self.data.get(at..at.checked_add(4)?)?.try_into().ok()?;
        Some(if self.big_endian {
            u32::from_be_bytes(bytes)
        } else {
            u32::from_le_bytes(bytes)
        })
    }

    /// The value of (0002,0000), which must come first with a 4-byte value; moves past it.
    fn meta_group_length(&mut self) -> Option<u32> {
        let tag = self.peek_tag()?;
        let (length, value_start) = self.header_in_meta(tag)?;
        if tag != META_GROUP_LENGTH || length != 4 {
            return None;
        }
        let value = self.u32_at(value_start)?;
        self.pos = value_start + 4;
        Some(value)
    }

    /// An element header in the meta group (explicit VR little endian; items and delimiters
    /// have no VR).
    fn header_in_meta(&self, tag: (u16, u16)) -> Option<(u32, usize)> {
        if tag.0 == DELIMITER_GROUP {
            Some((self.u32_at(self.pos + 4)?, self.pos + 8))
        } else {
            self.explicit_header()
        }
    }

    fn peek_tag(&self) -> Option<(u16, u16)> {
        Some((self.u16_at(self.pos)?, self.u16_at(self.pos + 2)?))
    }

    fn vr(&self) -> Option<&[u8]> {
        self.data.get(self.pos + 4..self.pos + 6)
    }

    /// Length and value offset of an explicit-VR element at `pos`.
    fn explicit_header(&self) -> Option<(u32, usize)> {
        if has_long_length(self.vr()?) {
            Some((self.u32_at(self.pos + 8)?, self.pos + 12))
        } else {
            Some((u32::from(self.u16_at(self.pos + 6)?), self.pos + 8))
        }
    }

    fn check_fits(&self, length: u32, value_start: usize, tag: (u16, u16)) -> Result<(), String> {
        let remaining = self.data.len().saturating_sub(value_start);
        if length != UNDEFINED_LENGTH && length as usize > remaining {
            return Err(format!(
                "element ({:04X},{:04X}) at byte {} declares {length} bytes, but only {remaining} remain",
                tag.0,
                tag.1,
                self.pos + SCAN_START
            ));
        }
        Ok(())
    }

    fn open_container(&mut self, kind: Container, end: Option<usize>) -> Result<(), String> {
        if self.open.len() >= MAX_NESTING {
            return Err(format!(
                "sequences nest deeper than {MAX_NESTING} levels at byte {}",
                self.pos + SCAN_START
            ));
        }
        self.open.push((kind, end));
        Ok(())
    }

    fn data_set(&mut self) -> Result<(), String> {
        loop {
            // Close every defined-length container that ends here.
            while let Some(&(_, Some(end))) = self.open.last() {
                if self.pos < end {
                    break;
                }
                self.open.pop();
            }
            let Some(tag) = self.peek_tag() else {
                return Ok(());
            };
            if tag.0 == DELIMITER_GROUP {
                if !self.delimiter_group(tag)? {
                    return Ok(());
                }
                continue;
            }
            let header = if self.explicit_vr {
                self.explicit_header()
                    .zip(self.vr())
                    .map(|((length, start), vr)| (length, start, VR::from_binary([vr[0], vr[1]])))
            } else {
                self.u32_at(self.pos + 4)
                    .map(|length| (length, self.pos + 8, dictionary_vr(tag)))
            };
            let Some((length, value_start, vr)) = header else {
                return Ok(());
            };
            let is_sequence = vr == Some(VR::SQ);
            self.check_fits(length, value_start, tag)?;
            if length == UNDEFINED_LENGTH {
                // Encapsulated pixel data holds fragments; dicom-rs reads every other
                // undefined-length element as a sequence, whatever its VR.
                let kind = if tag == PIXEL_DATA && !is_sequence {
                    Container::Encapsulated
                } else {
                    Container::Elements
                };
                self.open_container(kind, None)?;
                self.pos = value_start;
            } else if is_sequence {
                self.open_container(Container::Elements, Some(value_start + length as usize))?;
                self.pos = value_start;
            } else {
                self.pos = value_start + consumed_bytes(vr, length);
            }
        }
    }

    /// Items, delimiters and other (FFFE,xxxx) elements. Returns false when the scan should
    /// stop (left to dicom-rs).
    fn delimiter_group(&mut self, tag: (u16, u16)) -> Result<bool, String> {
        let Some(length) = self.u32_at(self.pos + 4) else {
            return Ok(false);
        };
        let value_start = self.pos + 8;
        match tag.1 {
            ITEM => {
                self.check_fits(length, value_start, tag)?;
                let parent = self.open.last().map(|&(kind, _)| kind);
                if parent == Some(Container::Encapsulated) {
                    if length == UNDEFINED_LENGTH {
                        return Ok(false);
                    }
                    self.pos = value_start + length as usize;
                } else {
                    let end = (length != UNDEFINED_LENGTH).then(|| value_start + length as usize);
                    self.open_container(Container::Elements, end)?;
                    self.pos = value_start;
                }
            }
            ITEM_DELIMITER | SEQUENCE_DELIMITER => {
                self.open.pop();
                self.pos = value_start;
            }
            // Any other (FFFE,xxxx) is an ordinary element to dicom-rs: tag, 4-byte length,
            // value (or, with undefined length, a sequence).
            _ => {
                self.check_fits(length, value_start, tag)?;
                if length == UNDEFINED_LENGTH {
                    self.open_container(Container::Elements, None)?;
                    self.pos = value_start;
                } else {
                    self.pos = value_start + length as usize;
                }
            }
        }
        Ok(true)
    }
}

/// Explicit-VR value representations with a 2-byte length (PS3.5 §7.1.2); all others (and
/// unknown ones, as dicom-rs reads them) have 2 reserved bytes and a 4-byte length.
fn has_long_length(vr: &[u8]) -> bool {
    !matches!(
        vr,
        b"AE"
            | b"AS"
            | b"AT"
            | b"CS"
            | b"DA"
            | b"DS"
            | b"DT"
            | b"FL"
            | b"FD"
            | b"IS"
            | b"LO"
            | b"LT"
            | b"PN"
            | b"SH"
            | b"SL"
            | b"SS"
            | b"ST"
            | b"TM"
            | b"UI"
            | b"UL"
            | b"US"
    )
}

/// The VR an implicit-VR reader gives a tag: the dictionary's (unknown tags are UN).
fn dictionary_vr((group, element): (u16, u16)) -> Option<VR> {
    StandardDataDictionary
        .by_tag(Tag(group, element))
        .map(|entry| entry.vr().relaxed())
}

/// The bytes dicom-rs consumes for a value of `length` bytes: binary numbers are read whole,
/// so a length that is not a multiple of the number size leaves the rest unread (and the
/// next element header starts there).
fn consumed_bytes(vr: Option<VR>, length: u32) -> usize {
    let size: u32 = match vr {
        Some(VR::US | VR::OW | VR::SS) => 2,
        Some(VR::FL | VR::OF | VR::SL | VR::OL | VR::UL | VR::AT) => 4,
        Some(VR::FD | VR::OD | VR::SV | VR::OV | VR::UV) => 8,
        _ => 1,
    };
    (length - length % size) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn explicit_le(tag: (u16, u16), vr: &[u8; 2], value_length: u32) -> Vec<u8> {
        let mut bytes = Vec::new();
        bytes.extend_from_slice(&tag.0.to_le_bytes());
        bytes.extend_from_slice(&tag.1.to_le_bytes());
        bytes.extend_from_slice(vr);
        if has_long_length(vr) {
            bytes.extend_from_slice(&[0, 0]);
            bytes.extend_from_slice(&value_length.to_le_bytes());
        } else {
            bytes.extend_from_slice(&(value_length as u16).to_le_bytes());
        }
        bytes
    }

    /// A meta group holding only the group length, then `data_set`.
    fn with_meta(data_set: &[u8]) -> Vec<u8> {
        let mut bytes = explicit_le(META_GROUP_LENGTH, b"UL", 4);
        bytes.extend_from_slice(&0u32.to_le_bytes());
        bytes.extend_from_slice(data_set);
        bytes
    }

    #[test]
    fn an_oversized_length_is_refused_and_a_fitting_one_is_not() {
        let mut bytes = explicit_le((0x0008, 0x0060), b"CS", 8);
        bytes.extend_from_slice(b"RTSTRUCT");
        assert_eq!(prescan(&with_meta(&bytes)), Ok(()));
        let mut sequence = explicit_le((0x3006, 0x0020), b"SQ", UNDEFINED_LENGTH);
        sequence.extend_from_slice(&[0xFE, 0xFF, 0x00, 0xE0, 0xFF, 0xFF, 0xFF, 0xFF]);
        sequence.extend_from_slice(&explicit_le((0x3006, 0x0050), b"OB", 0xFFF0));
        let err = prescan(&with_meta(&sequence)).unwrap_err();
        assert!(err.contains("(3006,0050)"), "{err}");
    }

    #[test]
    fn deep_nesting_is_refused() {
        let mut bytes = Vec::new();
        for _ in 0..=MAX_NESTING {
            bytes.extend_from_slice(&explicit_le((0x3006, 0x0020), b"SQ", UNDEFINED_LENGTH));
        }
        let err = prescan(&with_meta(&bytes)).unwrap_err();
        assert!(err.contains("nest"), "{err}");
    }
}
