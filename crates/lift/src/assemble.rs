//! Welding lifted patches into one mesh by contour identity.

use std::hash::BuildHasher;

use rayon::prelude::*;
use strata_core::{DVec3, TriMesh, VertexClass};

use crate::{ContourKey, KeyMap, LayerPatch};

/// Collects the patches of one object (layers, caps) into a single mesh. Contour vertices with the
/// same [`ContourKey`] become one vertex; Steiner points stay distinct. The output order depends
/// only on the order of [`MeshAssembler::add`] calls, so adding patches in layer order gives the
/// same mesh whatever produced them.
#[derive(Debug, Default)]
pub struct MeshAssembler {
    mesh: TriMesh,
    contour_index: KeyMap<u32>,
}

impl MeshAssembler {
    /// An empty assembler.
    pub fn new() -> Self {
        MeshAssembler::default()
    }

    /// Adds one patch.
    pub fn add(&mut self, patch: &LayerPatch) {
        let mut local = Vec::with_capacity(patch.vertices.len());
        for v in &patch.vertices {
            let index = match v.key {
                Some(key) => *self
                    .contour_index
                    .entry(key)
                    .or_insert_with(|| self.mesh.push_vertex(v.position, v.class)),
                None => self.mesh.push_vertex(v.position, v.class),
            };
            local.push(index);
        }
        self.mesh
            .triangles
            .extend(patch.triangles.iter().map(|t| t.map(|v| local[v as usize])));
    }

    /// The welded mesh.
    pub fn finish(self) -> TriMesh {
        self.mesh
    }
}

/// Welds `patches`, in this order, into the mesh that [`MeshAssembler::add`] on each of them
/// in turn would make (the same vertices in the same order, the same triangles), on rayon's
/// threads.
///
/// A contour key's owner is its first occurrence in patch order; every vertex that is not an
/// owner's repeat gets the next index, patch by patch. So: the keyed vertices of every patch
/// are dealt into shards by hash (in parallel over patches), each shard finds its keys' owners
/// by walking its vertices in patch order (in parallel over shards), a prefix sum over the
/// patches' new-vertex counts gives every patch its index range, and each patch then writes its
/// own vertices and triangles into its ranges of the mesh (in parallel over patches).
///
/// # Panics
/// If the mesh would have 2³² vertices or more (as [`TriMesh::push_vertex`]).
pub fn assemble_in_parallel(patches: &[&LayerPatch]) -> TriMesh {
    const SHARDS: usize = 64;
    let hasher = std::hash::BuildHasherDefault::<crate::KeyHasher>::default();
    let shard_of = |key: &ContourKey| (hasher.hash_one(key) % SHARDS as u64) as usize;
    // Per patch, per shard: (key, vertex index in the patch), in vertex order.
    let dealt: Vec<Vec<Vec<(ContourKey, u32)>>> = patches
        .par_iter()
        .map(|patch| {
            let mut shards = vec![Vec::new(); SHARDS];
            for (i, v) in patch.vertices.iter().enumerate() {
                if let Some(key) = v.key {
                    shards[shard_of(&key)].push((key, i as u32));
                }
            }
            shards
        })
        .collect();
    // Per shard: every repeat (patch, vertex) with its owner (patch, vertex).
    let repeats: Vec<Vec<[(u32, u32); 2]>> = (0..SHARDS)
        .into_par_iter()
        .map(|shard| {
            let mut owners: KeyMap<(u32, u32)> = KeyMap::default();
            let mut repeats = Vec::new();
            for (p, shards) in dealt.iter().enumerate() {
                for &(key, i) in &shards[shard] {
                    let owner = *owners.entry(key).or_insert((p as u32, i));
                    if owner != (p as u32, i) {
                        repeats.push([(p as u32, i), owner]);
                    }
                }
            }
            repeats
        })
        .collect();
    drop(dealt);

    let mut is_repeat: Vec<Vec<bool>> = patches
        .iter()
        .map(|p| vec![false; p.vertices.len()])
        .collect();
    for &[(p, i), _] in repeats.iter().flatten() {
        is_repeat[p as usize][i as usize] = true;
    }
    let new_counts: Vec<usize> = is_repeat
        .iter()
        .map(|r| r.iter().filter(|&&repeat| !repeat).count())
        .collect();
    let vertex_count: usize = new_counts.iter().sum();
    assert!(
        u32::try_from(vertex_count).is_ok(),
        "a TriMesh holds < 2^32 vertices"
    );
    let triangle_count: usize = patches.iter().map(|p| p.triangles.len()).sum();

    let mut mesh = TriMesh {
        positions: vec![DVec3::ZERO; vertex_count],
        triangles: vec![[0; 3]; triangle_count],
        classes: vec![VertexClass::Contour; vertex_count],
    };
    // Each patch's ranges of the three arrays, in patch order.
    let mut jobs = Vec::with_capacity(patches.len());
    let (mut positions, mut classes, mut triangles) = (
        &mut mesh.positions[..],
        &mut mesh.classes[..],
        &mut mesh.triangles[..],
    );
    let mut base = 0u32;
    for ((patch, repeat), &count) in patches.iter().zip(&is_repeat).zip(&new_counts) {
        let (p, rest_p) = std::mem::take(&mut positions).split_at_mut(count);
        let (c, rest_c) = std::mem::take(&mut classes).split_at_mut(count);
        let (t, rest_t) = std::mem::take(&mut triangles).split_at_mut(patch.triangles.len());
        (positions, classes, triangles) = (rest_p, rest_c, rest_t);
        jobs.push((*patch, repeat, base, p, c, t));
        // `vertex_count` fits in u32 (asserted above), so every partial sum does.
        base += count as u32;
    }
    // Every vertex's index in the mesh; a repeat's is filled in from its owner below.
    let mut locals: Vec<Vec<u32>> = jobs
        .par_iter_mut()
        .map(|(patch, repeat, base, positions, classes, _)| {
            let mut next = *base;
            let mut slot = 0;
            let mut local = Vec::with_capacity(patch.vertices.len());
            for (v, &is_repeat) in patch.vertices.iter().zip(repeat.iter()) {
                if is_repeat {
                    local.push(u32::MAX);
                } else {
                    positions[slot] = v.position;
                    classes[slot] = v.class;
                    slot += 1;
                    local.push(next);
                    next += 1;
                }
            }
            local
        })
        .collect();
    // An owner comes first in patch order and is never itself a repeat, so its index is final.
    for &[(p, i), (op, oi)] in repeats.iter().flatten() {
        locals[p as usize][i as usize] = locals[op as usize][oi as usize];
    }
    jobs.into_par_iter()
        .zip(&locals)
        .for_each(|((patch, _, _, _, _, triangles), local)| {
            for (out, t) in triangles.iter_mut().zip(&patch.triangles) {
                *out = t.map(|v| local[v as usize]);
            }
        });
    mesh
}

#[cfg(test)]
mod tests {
    use strata_core::DVec2;

    use super::*;
    use crate::PatchVertex;

    /// A patch of `n` vertices: vertex `i` is keyed by `keys[i]` (a point of slice 0) or is a
    /// Steiner point, and the triangles are a fan of consecutive vertices.
    fn patch(keys: &[Option<u32>], z: f64) -> LayerPatch {
        let vertices = keys
            .iter()
            .enumerate()
            .map(|(i, key)| PatchVertex {
                key: key.map(|k| ContourKey::new(0, DVec2::new(f64::from(k), 0.5))),
                position: DVec3::new(key.map_or(i as f64 + 0.25, f64::from), 0.5, z),
                class: if key.is_some() {
                    VertexClass::Contour
                } else {
                    VertexClass::Steiner
                },
            })
            .collect();
        let triangles = (1..keys.len().saturating_sub(1) as u32)
            .map(|i| [0, i, i + 1])
            .collect();
        LayerPatch {
            vertices,
            triangles,
            quality: Default::default(),
        }
    }

    fn serial(patches: &[&LayerPatch]) -> TriMesh {
        let mut assembler = MeshAssembler::new();
        for patch in patches {
            assembler.add(patch);
        }
        assembler.finish()
    }

    #[test]
    fn the_parallel_weld_makes_the_serial_mesh() {
        // Keys repeated within a patch, across neighbouring and distant patches, Steiner
        // points between them, an empty patch, and enough keys to fill every shard.
        let mut patches = vec![
            patch(&[Some(1), Some(2), None, Some(1), Some(3)], 0.0),
            patch(&[], 0.0),
            patch(&[Some(3), None, None, Some(4), Some(2)], 1.0),
            patch(&[Some(4), Some(5), Some(1)], 2.0),
        ];
        for round in 0..20u32 {
            let keys: Vec<Option<u32>> = (0..200)
                .map(|i| ((i * 7 + round) % 5 != 0).then_some((i * 13 + round * 31) % 500))
                .collect();
            patches.push(patch(&keys, f64::from(round)));
        }
        let refs: Vec<&LayerPatch> = patches.iter().collect();
        let expected = serial(&refs);
        assert!(expected.vertex_count() < patches.iter().map(|p| p.vertices.len()).sum());
        assert_eq!(assemble_in_parallel(&refs), expected);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            assert_eq!(pool.install(|| assemble_in_parallel(&refs)), expected);
        }
        assert_eq!(assemble_in_parallel(&[]), TriMesh::default());
    }
}
