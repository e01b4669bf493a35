//! Writes a [`ContourStack`] as `strata-contours/1` JSON.

use std::fmt::Write as _;

use strata_core::{ContourError, ContourStack, Location, ValidationLimits};

use super::FORMAT_TAG;

/// The stack as `strata-contours/1` JSON text, one contour a line, every number in Rust's
/// shortest round-trip form so that reading it back gives the same `f64`s bit for bit.
///
/// The output depends on nothing but the stack, so it is byte-identical from run to run. JSON
/// cannot spell NaN or infinity: a non-finite coordinate is an error.
pub fn contours_to_json(stack: &ContourStack) -> Result<String, ContourError> {
    let finite_only = ValidationLimits {
        max_abs_coordinate: f64::INFINITY,
    };
    let mut out = String::new();
    out.push_str("{\n");
    let _ = writeln!(out, "  \"format\": {},", quote(FORMAT_TAG));
    if let Some(units) = &stack.units {
        let _ = writeln!(out, "  \"units\": {},", quote(units));
    }
    out.push_str("  \"objects\": [");
    for (o, object) in stack.objects.iter().enumerate() {
        out.push_str(if o == 0 { "\n" } else { ",\n" });
        let _ = write!(
            out,
            "    {{\n      \"name\": {},\n      \"slices\": [",
            quote(&object.name)
        );
        for (s, slice) in object.slices.iter().enumerate() {
            let location = Location::object(o, &object.name).with_slice(s, Some(slice.z));
            let check = |axis, value, location: &Location| {
                finite_only
                    .check_coordinate(axis, value)
                    .map_err(|problem| ContourError {
                        location: Box::new(location.clone()),
                        problem,
                    })
            };
            check("z", slice.z, &location)?;
            out.push_str(if s == 0 { "\n" } else { ",\n" });
            let _ = write!(
                out,
                "        {{\n          \"z\": {},\n          \"contours\": [",
                number(slice.z)
            );
            for (r, ring) in slice.rings.iter().enumerate() {
                out.push_str(if r == 0 { "\n" } else { ",\n" });
                out.push_str("            [");
                for (p, point) in ring.points.iter().enumerate() {
                    let at = location.clone().with_contour(r).with_point(p);
                    check("x", point.x, &at)?;
                    check("y", point.y, &at)?;
                    if p > 0 {
                        out.push_str(", ");
                    }
                    let _ = write!(out, "[{}, {}]", number(point.x), number(point.y));
                }
                out.push(']');
            }
            out.push_str(if slice.rings.is_empty() {
                "]\n        }"
            } else {
                "\n          ]\n        }"
            });
        }
        out.push_str(if object.slices.is_empty() {
            "]\n    }"
        } else {
            "\n      ]\n    }"
        });
    }
    out.push_str(if stack.objects.is_empty() {
        "]\n}\n"
    } else {
        "\n  ]\n}\n"
    });
    Ok(out)
}

/// A JSON string literal.
fn quote(s: &str) -> String {
    // Serialising a &str cannot fail; fall back to a plain quote only to avoid a panic path.
    serde_json::to_string(s).unwrap_or_else(|_| format!("\"{s}\""))
}

/// A finite `f64` in shortest round-trip form (`Debug` keeps the `.0` of whole numbers).
fn number(value: f64) -> String {
    format!("{value:?}")
}
