//! Arbitrary bytes as a small contour stack, deterministically: the input side of the
//! whole-pipeline fuzz target, shared with the tests that replay its regressions.
//!
//! The bytes are read as a little program: a header (objects, scale, offset, cap kind,
//! optimiser), then per object its slices, per slice its rings, per ring its points. Points lie
//! on a coarse 32 × 32 grid with optional nudges (half a cell, or one ulp either way), so that
//! a mutating fuzzer meets shared vertices, collinear runs, touching and identical rings and
//! 1-ulp near misses within a few mutations. Missing bytes read as zero; rings the contour
//! model rejects are left out, so every decoded stack is valid input.

use strata::Caps;
use strata::core::{ContourObject, ContourStack, DVec2, Ring, Slice, ValidationLimits};

use crate::case::Config;
use crate::generate::ring_is_usable;

/// Most objects, slices per object, rings per slice and points per ring a decoded stack has:
/// small, so that one fuzz input runs in milliseconds.
pub const MAX_OBJECTS: usize = 3;
/// See [`MAX_OBJECTS`].
pub const MAX_SLICES: usize = 5;
/// See [`MAX_OBJECTS`].
pub const MAX_RINGS: usize = 4;
/// See [`MAX_OBJECTS`].
pub const MAX_POINTS: usize = 12;

const SCALES: [f64; 8] = [1.0, 0.5, 1.0 / 1024.0, 1e-3, 0.1, 1e4, 4096.0, 3.0];
const OFFSETS: [f64; 4] = [0.0, 1e6, -1e6, 12345.678];
const STEPS: [f64; 8] = [1.0, 0.5, 2.0, 1e-3, 1e3, 0.1, 7.0, 1.0 / 3.0];

struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl Bytes<'_> {
    fn next(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    fn exhausted(&self) -> bool {
        self.at >= self.data.len()
    }
}

fn nudge(x: f64, code: u8) -> f64 {
    match code {
        5 => x + 0.5,
        6 => f64::from_bits(x.to_bits().wrapping_add(1)),
        7 if x != 0.0 => f64::from_bits(x.to_bits() - 1),
        _ => x,
    }
}

fn coordinate(byte: u8) -> f64 {
    // High five bits: a cell in -16..16; low three bits: the nudge.
    let cell = f64::from((byte >> 3) as i8 - 16);
    nudge(cell, byte & 7)
}

/// The stack and the configuration that `data` encodes, or `None` when the bytes decode to no
/// valid stack (for example, every ring was degenerate).
pub fn stack_from_bytes(data: &[u8]) -> Option<(ContourStack, Config)> {
    let mut bytes = Bytes { data, at: 0 };
    let header = bytes.next();
    let objects = 1 + usize::from(header) % MAX_OBJECTS;
    let config = Config {
        caps: if header & 0x10 != 0 {
            Caps::Tent
        } else {
            Caps::Flat
        },
        optimise: header & 0x20 != 0,
        threads: Some(1),
    };
    let transform = bytes.next();
    let scale = SCALES[usize::from(transform) % SCALES.len()];
    let offset = OFFSETS[usize::from(transform >> 3) % OFFSETS.len()];
    let mut stack = ContourStack {
        units: None,
        objects: Vec::new(),
    };
    for o in 0..objects {
        let slices = 1 + usize::from(bytes.next()) % MAX_SLICES;
        let mut object = ContourObject {
            name: format!("o{o}"),
            slices: Vec::new(),
        };
        let mut z = 0.0;
        for k in 0..slices {
            let head = bytes.next();
            if k > 0 {
                z += STEPS[usize::from(head >> 5) % STEPS.len()] * scale;
            }
            let mut slice = Slice {
                z,
                rings: Vec::new(),
            };
            let rings = usize::from(head) % (MAX_RINGS + 1);
            for _ in 0..rings {
                let n = 3 + usize::from(bytes.next()) % (MAX_POINTS - 2);
                let points = (0..n)
                    .map(|_| {
                        let (x, y) = (coordinate(bytes.next()), coordinate(bytes.next()));
                        DVec2::new(x * scale + offset, y * scale + offset)
                    })
                    .collect();
                let ring = Ring::new(points);
                if ring_is_usable(&ring) {
                    slice.rings.push(ring);
                }
            }
            object.slices.push(slice);
            if bytes.exhausted() {
                break;
            }
        }
        stack.objects.push(object);
        if bytes.exhausted() {
            break;
        }
    }
    stack
        .validate(&ValidationLimits::default())
        .is_ok()
        .then_some((stack, config))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decoding_is_deterministic_and_always_valid() {
        let mut state: u64 = 1;
        for len in 0..400 {
            let data: Vec<u8> = (0..len)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state as u8
                })
                .collect();
            let first = stack_from_bytes(&data);
            assert_eq!(first, stack_from_bytes(&data));
            if let Some((stack, _)) = first {
                stack.validate(&ValidationLimits::default()).unwrap();
                assert!(stack.objects.len() <= MAX_OBJECTS);
            }
        }
    }

    #[test]
    fn a_square_decodes() {
        // One object, one slice with one ring of four points: (0,0) (4,0) (4,4) (0,4) in cells.
        let c = |cell: i8| ((cell + 16) as u8) << 3;
        let data = [
            0,
            0,
            0,
            1,
            1,
            c(0),
            c(0),
            c(4),
            c(0),
            c(4),
            c(4),
            c(0),
            c(4),
        ];
        let (stack, config) = stack_from_bytes(&data).expect("a valid square");
        assert_eq!(config.caps, Caps::Flat);
        assert_eq!(stack.objects[0].slices[0].rings[0].points.len(), 4);
    }
}
