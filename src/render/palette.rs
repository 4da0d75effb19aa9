//! The fixed 256-colour palette every frame is drawn in: a few flat colours (background,
//! text, goal outlines) and, per material, [`SHADES`] brightness levels of its base colour
//! (flat shading picks a level from the facet's angle to the light). Frames are palette
//! indices, so GIF and PNG encoding need no colour quantisation and are deterministic.

/// Brightness levels per material.
pub const SHADES: u8 = 16;

/// Palette index of the background.
pub const BACKGROUND: u8 = 0;
/// Text and its shadow.
pub const TEXT: u8 = 1;
pub const TEXT_SHADOW: u8 = 2;
/// Goal outlines: goal_1 and goal_2 (lighter tints of their blocks' colours).
pub const GOAL_1: u8 = 3;
pub const GOAL_2: u8 = 4;
/// The index a GIF frame uses for "unchanged since the previous frame".
pub const TRANSPARENT: u8 = 255;

const FIRST_MATERIAL: u8 = 8;

/// What a surface is made of (its base colour).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Material {
    /// The floor inside the arena wall.
    Floor,
    /// The floor outside the wall.
    Outside,
    Wall,
    /// The upper link (motor housing).
    UpperLink,
    MiddleLink,
    LowerLink,
    Fingertip,
    Block1,
    Block2,
}

impl Material {
    pub const ALL: [Material; 9] = [
        Material::Floor,
        Material::Outside,
        Material::Wall,
        Material::UpperLink,
        Material::MiddleLink,
        Material::LowerLink,
        Material::Fingertip,
        Material::Block1,
        Material::Block2,
    ];

    fn ordinal(self) -> u8 {
        Material::ALL
            .iter()
            .position(|m| *m == self)
            .unwrap_or_default() as u8
    }

    /// Base colour at full brightness.
    pub fn rgb(self) -> [u8; 3] {
        match self {
            Material::Floor => [214, 210, 200],
            Material::Outside => [104, 112, 126],
            Material::Wall => [200, 198, 190],
            Material::UpperLink => [96, 98, 110],
            Material::MiddleLink => [184, 188, 198],
            Material::LowerLink => [128, 134, 150],
            Material::Fingertip => [250, 250, 250],
            Material::Block1 => [230, 64, 48],
            Material::Block2 => [40, 120, 240],
        }
    }

    /// The palette index of this material at brightness `level` (0 darkest).
    pub fn index(self, level: u8) -> u8 {
        FIRST_MATERIAL + self.ordinal() * SHADES + level.min(SHADES - 1)
    }

    /// The material a palette index shows, if it is a material's shade.
    pub fn of_index(index: u8) -> Option<Material> {
        let k = index.checked_sub(FIRST_MATERIAL)? / SHADES;
        Material::ALL.get(k as usize).copied()
    }
}

/// Brightness of shade `level`: from 0.3 (facing away from the light) to 1.
fn brightness(level: u8) -> f64 {
    0.3 + 0.7 * f64::from(level) / f64::from(SHADES - 1)
}

/// The whole palette, 256 RGB triples.
pub fn palette() -> [[u8; 3]; 256] {
    let mut p = [[0u8; 3]; 256];
    p[BACKGROUND as usize] = [36, 40, 48];
    p[TEXT as usize] = [255, 255, 255];
    p[TEXT_SHADOW as usize] = [0, 0, 0];
    p[GOAL_1 as usize] = [255, 170, 150];
    p[GOAL_2 as usize] = [150, 215, 255];
    p[TRANSPARENT as usize] = [255, 0, 255];
    for m in Material::ALL {
        let base = m.rgb();
        for level in 0..SHADES {
            let b = brightness(level);
            p[m.index(level) as usize] = base.map(|c| (f64::from(c) * b).round() as u8);
        }
    }
    p
}

/// The palette as PLTE bytes (r, g, b, r, g, b, ...).
pub fn palette_bytes() -> Vec<u8> {
    palette().iter().flatten().copied().collect()
}

/// The material whose shade has exactly this colour (for tests and tools reading frames).
pub fn material_of_rgb(rgb: [u8; 3]) -> Option<Material> {
    let p = palette();
    Material::ALL
        .into_iter()
        .find(|m| (0..SHADES).any(|l| p[m.index(l) as usize] == rgb))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_are_distinct_between_materials_and_indices_round_trip() {
        let p = palette();
        for m in Material::ALL {
            for l in 0..SHADES {
                let i = m.index(l);
                assert!(i < TRANSPARENT);
                assert_eq!(Material::of_index(i), Some(m));
                assert_eq!(material_of_rgb(p[i as usize]), Some(m), "{m:?} {l}");
            }
        }
        assert_eq!(Material::of_index(GOAL_2), None);
        assert_eq!(material_of_rgb(p[GOAL_1 as usize]), None);
    }
}
