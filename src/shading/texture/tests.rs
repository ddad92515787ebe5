//! Unit tests of image lookups and the checker through `Texture`.

use glam::DVec2;

use super::*;

#[test]
fn huge_texture_coordinates_do_not_overflow() {
    // Regression: `x.floor() as i64` saturated and `x0 + 1` overflowed
    // (a panic with overflow checks on) for a plane seen at the horizon.
    let image = tiny();
    for uv in [
        DVec2::new(1e300, -1e300),
        DVec2::new(-1e19, 9.3e18),
        DVec2::splat(f64::MAX),
    ] {
        for filter in [
            FilterMode::Bilinear,
            FilterMode::Nearest,
            FilterMode::Trilinear,
            FilterMode::Anisotropic,
        ] {
            for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
                assert!(image.sample(uv, None, filter, wrap, wrap).is_finite());
            }
        }
    }
}

/// 2x2 image: red, green / blue, white (linear values).
fn tiny() -> ImageTexture {
    ImageTexture::from_linear_texels(
        2,
        2,
        vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
    )
    .expect("valid")
}

#[test]
fn nearest_returns_the_containing_texel() {
    let t = tiny();
    let r = WrapMode::Repeat;
    assert_eq!(
        t.sample(DVec2::new(0.25, 0.25), None, FilterMode::Nearest, r, r),
        Color::new(1.0, 0.0, 0.0)
    );
    assert_eq!(
        t.sample(DVec2::new(0.75, 0.75), None, FilterMode::Nearest, r, r),
        Color::ONE
    );
    assert_eq!(
        t.sample(DVec2::new(1.25, 0.25), None, FilterMode::Nearest, r, r),
        Color::new(1.0, 0.0, 0.0)
    );
}

#[test]
fn bilinear_at_texel_centres_and_between_them() {
    let t = tiny();
    let c = WrapMode::Clamp;
    assert_eq!(
        t.sample(DVec2::new(0.25, 0.25), None, FilterMode::Bilinear, c, c),
        Color::new(1.0, 0.0, 0.0)
    );
    // The image centre is the mean of all four texels.
    let centre = t.sample(DVec2::new(0.5, 0.5), None, FilterMode::Bilinear, c, c);
    assert!((centre - Color::new(0.5, 0.5, 0.5)).length() < 1e-12, "{centre}");
    // Halfway between red and green on the top row.
    let top = t.sample(DVec2::new(0.5, 0.25), None, FilterMode::Bilinear, c, c);
    assert!((top - Color::new(0.5, 0.5, 0.0)).length() < 1e-12, "{top}");
}

#[test]
fn wrap_modes_map_indices_as_documented() {
    let cases = [(-1, [3, 0, 0]), (4, [0, 3, 3]), (5, [1, 3, 2]), (-5, [3, 0, 3])];
    for (index, [repeat, clamp, mirror]) in cases {
        assert_eq!(wrap_index(index, 4, WrapMode::Repeat), repeat, "repeat {index}");
        assert_eq!(wrap_index(index, 4, WrapMode::Clamp), clamp, "clamp {index}");
        assert_eq!(wrap_index(index, 4, WrapMode::Mirror), mirror, "mirror {index}");
    }
}

#[test]
fn bilinear_repeat_blends_across_the_edge_and_clamp_does_not() {
    let t = tiny();
    let (r, c) = (WrapMode::Repeat, WrapMode::Clamp);
    // u = 0 is halfway between the last column and the first when repeating.
    let repeated = t.sample(DVec2::new(0.0, 0.25), None, FilterMode::Bilinear, r, c);
    assert!(
        (repeated - Color::new(0.5, 0.5, 0.0)).length() < 1e-12,
        "{repeated}"
    );
    let clamped = t.sample(DVec2::new(0.0, 0.25), None, FilterMode::Bilinear, c, c);
    assert_eq!(clamped, Color::new(1.0, 0.0, 0.0));
}

#[test]
fn checker_alternates_and_transform_applies() {
    let texture = Texture {
        pattern: Pattern::Checker {
            colors: [Color::ZERO, Color::ONE],
            scale: 1.0,
            filter: FilterMode::Nearest,
        },
        scale: DVec2::ONE,
        rotation: DVec2::new(1.0, 0.0),
        offset: DVec2::ZERO,
    };
    assert_eq!(texture.evaluate(DVec2::new(0.5, 0.5), None, &[]), Color::ZERO);
    assert_eq!(texture.evaluate(DVec2::new(1.5, 0.5), None, &[]), Color::ONE);
    assert_eq!(texture.evaluate(DVec2::new(-0.5, 0.5), None, &[]), Color::ONE);
    let shifted = Texture {
        offset: DVec2::new(1.0, 0.0),
        ..texture
    };
    assert_eq!(shifted.evaluate(DVec2::new(0.5, 0.5), None, &[]), Color::ONE);
}

#[test]
fn pyramid_levels_halve_down_to_one_texel_and_keep_the_mean() {
    let texels: Vec<[f32; 3]> = (0..12).map(|i| [i as f32, 0.0, 1.0]).collect();
    let image = ImageTexture::from_linear_texels(4, 3, texels).expect("valid");
    // 4x3 -> 2x1 -> 1x1.
    assert_eq!(image.level_count(), 3);
    let footprint = UvFootprint {
        along_x: DVec2::new(100.0, 0.0),
        along_y: DVec2::new(0.0, 100.0),
    };
    let coarsest = image.sample(
        DVec2::splat(0.5),
        Some(&footprint),
        FilterMode::Trilinear,
        WrapMode::Repeat,
        WrapMode::Repeat,
    );
    // The 2x1 level averages columns 0-1 and 2-3 of rows 0-1 (row 2 is
    // dropped by the halving): means 2.5 and 4.5, then 3.5.
    assert!((coarsest.x - 3.5).abs() < 1e-6, "{coarsest}");
    assert_eq!(coarsest.z, 1.0);
}

#[test]
fn footprint_of_one_texel_or_less_is_bilinear() {
    let image = tiny();
    let r = WrapMode::Repeat;
    let small = UvFootprint {
        along_x: DVec2::new(0.25, 0.0),
        along_y: DVec2::new(0.0, 0.25),
    };
    for uv in [DVec2::new(0.3, 0.6), DVec2::new(0.8, 0.1)] {
        let bilinear = image.sample(uv, None, FilterMode::Bilinear, r, r);
        for filter in [FilterMode::Trilinear, FilterMode::Anisotropic] {
            let filtered = image.sample(uv, Some(&small), filter, r, r);
            assert!((filtered - bilinear).length() < 1e-12, "{filter:?} at {uv}");
        }
    }
}

#[test]
fn anisotropic_keeps_the_short_axis_sharp() {
    // Vertical stripes (columns alternate black and white) seen with a
    // footprint long along v and one texel wide along u: anisotropic
    // filtering keeps the stripes, trilinear blurs them to grey.
    let width = 64;
    let texels: Vec<[f32; 3]> = (0..width * width)
        .map(|i| if (i % width) % 2 == 0 { [1.0; 3] } else { [0.0; 3] })
        .collect();
    let image = ImageTexture::from_linear_texels(width as u32, width as u32, texels).expect("valid");
    let footprint = UvFootprint {
        along_x: DVec2::new(1.0 / 64.0, 0.0),
        along_y: DVec2::new(0.0, 8.0 / 64.0),
    };
    let r = WrapMode::Repeat;
    let uv = DVec2::new(0.5 / 64.0, 0.5);
    let anisotropic = image.sample(uv, Some(&footprint), FilterMode::Anisotropic, r, r);
    let trilinear = image.sample(uv, Some(&footprint), FilterMode::Trilinear, r, r);
    assert!(anisotropic.x > 0.9, "{anisotropic}");
    assert!((trilinear.x - 0.5).abs() < 0.1, "{trilinear}");
}
