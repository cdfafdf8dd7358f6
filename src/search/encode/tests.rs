//! Unit tests of the encoding's private helpers; the encoding as a whole is
//! tested against direct LTL semantics in `tests/encoding.rs`.

use super::patterns::{like_robot_maps, renamings};

/// The count that decides whether a pattern is renamed is the number of
/// renamings made, over robots of two classes; each map is injective,
/// keeps classes, and the identity is among them.
#[test]
fn renamings_count_the_like_robot_maps() {
    // Robots 0, 1, 3, 4 of class 0; robots 2, 5 of class 2.
    let class = [0, 0, 2, 0, 0, 2];
    for robots in [
        vec![0],
        vec![0, 1],
        vec![0, 2],
        vec![0, 1, 2],
        vec![0, 1, 3, 5],
    ] {
        let maps = like_robot_maps(&robots, &class);
        assert_eq!(maps.len(), renamings(&robots, &class), "{robots:?}");
        let identity: Vec<usize> = (0..class.len()).collect();
        assert!(maps.contains(&identity), "{robots:?}");
        for map in &maps {
            let mut images: Vec<usize> = robots.iter().map(|&r| map[r]).collect();
            assert!(robots.iter().all(|&r| class[map[r]] == class[r]));
            images.sort_unstable();
            images.dedup();
            assert_eq!(images.len(), robots.len(), "{map:?}");
        }
    }
    // 4·3·2 for three of class 0 and 2 for one of class 2.
    assert_eq!(renamings(&[0, 1, 3, 5], &class), 48);
    // Four of twenty like robots: far past the cap.
    assert_eq!(renamings(&[0, 1, 2, 3], &[0; 20]), 20 * 19 * 18 * 17);
}
