mod common;
use common::*;
use strata_core::Colour::{Blue as B, Red as R};

#[test]
fn square() {
    let r = region((&[(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)], &[B, B, R, R]), &[]);
    let (t1, t2) = triangulate_checked(&r);
    println!("{}", listing(&t1));
    println!("{}", listing(&t2));
}
