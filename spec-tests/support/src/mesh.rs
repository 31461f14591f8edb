//! Checks over plain triangle lists (`[u32; 3]` vertex indices), so they
//! need no facekit type.

use std::collections::BTreeMap;

/// The first triangle (its position in `triangles`) with a vertex index not
/// below `vertex_count`, with that index.
pub fn first_index_out_of_range(
    triangles: &[[u32; 3]],
    vertex_count: usize,
) -> Option<(usize, u32)> {
    triangles.iter().enumerate().find_map(|(t, tri)| {
        tri.iter()
            .find(|&&i| i as usize >= vertex_count)
            .map(|&i| (t, i))
    })
}

/// Fails the test when a triangle of `what` names a vertex it does not have.
pub fn assert_indices_in_range(what: &str, triangles: &[[u32; 3]], vertex_count: usize) {
    if let Some((t, i)) = first_index_out_of_range(triangles, vertex_count) {
        panic!("{what}: triangle {t} names vertex {i}, but there are {vertex_count} vertices");
    }
}

/// The directed edges that two or more triangles traverse the same way:
/// where neighbouring triangles face opposite sides (and vertex normals
/// cancel). Empty for a consistently wound orientable surface.
pub fn same_way_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut directed: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for t in triangles {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    directed
        .into_iter()
        .filter(|&(_, n)| n > 1)
        .map(|(e, _)| e)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_out_of_range_are_found() {
        let tris = [[0, 1, 2], [2, 1, 3]];
        assert_eq!(first_index_out_of_range(&tris, 4), None);
        assert_eq!(first_index_out_of_range(&tris, 3), Some((1, 3)));
    }

    #[test]
    #[should_panic(expected = "quad: triangle 1 names vertex 3, but there are 3 vertices")]
    fn an_index_out_of_range_fails() {
        assert_indices_in_range("quad", &[[0, 1, 2], [2, 1, 3]], 3);
    }

    #[test]
    fn a_flipped_neighbour_shares_an_edge_the_same_way() {
        // A quad as two triangles wound alike, then with the second flipped.
        assert_eq!(same_way_edges(&[[0, 1, 2], [2, 1, 3]]), []);
        assert_eq!(same_way_edges(&[[0, 1, 2], [1, 2, 3]]), [(1, 2)]);
    }
}
