//! The colours of robots and regions, shared by the figures
//! ([`crate::render`]) and the Foxglove scene ([`crate::log::scene`]) so that a
//! robot looks the same in both.

/// The colour of robot `i` (0-based, world order) as RGB: a strong colour,
/// repeating after eight robots. Distinct from every [`region_colour`].
pub fn robot_colour(i: usize) -> [u8; 3] {
    const ROBOTS: [[u8; 3]; 8] = [
        [0x1f, 0x77, 0xb4], // blue
        [0xd6, 0x27, 0x28], // red
        [0x2c, 0xa0, 0x2c], // green
        [0x94, 0x67, 0xbd], // purple
        [0xff, 0x7f, 0x0e], // orange
        [0x8c, 0x56, 0x4b], // brown
        [0xe3, 0x77, 0xc2], // pink
        [0x17, 0xbe, 0xcf], // cyan
    ];
    ROBOTS[i % ROBOTS.len()]
}

/// The colour of region `i` (0-based, world order) as RGB, drawn translucent:
/// a soft colour, repeating after eight regions. Distinct from every
/// [`robot_colour`].
pub fn region_colour(i: usize) -> [u8; 3] {
    const REGIONS: [[u8; 3]; 8] = [
        [0x66, 0xc2, 0xa5],
        [0xfc, 0x8d, 0x62],
        [0x8d, 0xa0, 0xcb],
        [0xe7, 0x8a, 0xc3],
        [0xa6, 0xd8, 0x54],
        [0xff, 0xd9, 0x2f],
        [0xe5, 0xc4, 0x94],
        [0xb3, 0xb3, 0xb3],
    ];
    REGIONS[i % REGIONS.len()]
}
