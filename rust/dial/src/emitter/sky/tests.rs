use super::*;

fn default_sky(model: SkyModel) -> SkyDesc {
    SkyDesc {
        model,
        sun_disc: true,
        sun_size: 0.009_512,
        sun_intensity: 1.0,
        sun_elevation: 15f32.to_radians(),
        sun_rotation: 0.0,
        altitude: 100.0,
        air_density: 1.0,
        aerosol_density: 1.0,
        ozone_density: 1.0,
    }
}

/// ∫ map dΩ in linear Rec. 709 (the map's irradiance on a sphere, per channel).
fn integral(map: &Image) -> Vec3 {
    let (w, h) = (map.width(), map.height());
    let mut sum = Vec3::ZERO;
    for j in 0..h {
        let row: Vec3 = (0..w).map(|i| map.texel(i, j).truncate()).sum();
        sum += row * texel_solid_angle(j as usize, w as usize, h as usize);
    }
    sum
}

fn assert_finite_non_negative(map: &Image, what: &str) {
    for j in 0..map.height() {
        for i in 0..map.width() {
            let t = map.texel(i, j);
            assert!(t.is_finite() && t.min_element() >= 0.0, "{what}: texel ({i}, {j}) is {t}");
        }
    }
}

#[test]
fn maps_are_finite_and_non_negative_at_the_extremes() {
    for model in [SkyModel::SingleScattering, SkyModel::MultipleScattering] {
        let base = default_sky(model);
        let extremes = [
            SkyDesc { altitude: 0.0, ..base.clone() },
            SkyDesc { altitude: 100_000.0, ..base.clone() },
            SkyDesc { sun_elevation: -FRAC_PI_2, ..base.clone() },
            SkyDesc { sun_elevation: FRAC_PI_2, sun_rotation: 7.0, ..base.clone() },
            SkyDesc { sun_elevation: -0.002, ..base.clone() },
            SkyDesc { air_density: 0.0, aerosol_density: 0.0, ozone_density: 0.0, ..base.clone() },
            SkyDesc { air_density: 1000.0, aerosol_density: 1000.0, ozone_density: 1000.0, ..base.clone() },
            SkyDesc { sun_size: FRAC_PI_2, sun_intensity: 1000.0, ..base.clone() },
            SkyDesc { sun_size: 0.0, ..base.clone() },
            SkyDesc { sun_elevation: 3.0e38, sun_rotation: -3.0e38, ..base.clone() },
        ];
        for desc in extremes {
            let map = desc.bake().unwrap();
            assert_finite_non_negative(&map, &format!("{desc:?}"));
        }
    }
}

#[test]
fn out_of_range_settings_are_refused_by_name() {
    let base = default_sky(SkyModel::MultipleScattering);
    let cases = [
        ("sun_size", SkyDesc { sun_size: -0.1, ..base.clone() }),
        ("sun_size", SkyDesc { sun_size: f32::NAN, ..base.clone() }),
        ("altitude", SkyDesc { altitude: 1e9, ..base.clone() }),
        ("air_density", SkyDesc { air_density: -1.0, ..base.clone() }),
        ("ozone_density", SkyDesc { ozone_density: f32::INFINITY, ..base.clone() }),
        ("sun_elevation", SkyDesc { sun_elevation: f32::NAN, ..base.clone() }),
    ];
    for (name, desc) in cases {
        let message = desc.bake().unwrap_err().to_string();
        assert!(message.contains(name), "{name}: {message}");
    }
}

/// The sun disc's irradiance on a surface facing it is what its two precomputed radiances
/// and the limb darkening (0.8 of a uniform disc's power) give, whether the disc spans many
/// texels, a few, or less than one (then splatted): the map's resolution must not change the
/// sun's power. Tolerance 1 %: the colour's linear blend over the disc and the small-disc 0.8
/// are approximations of that order (a disc of 0.1 rad: 0.2 %); the texel averaging itself
/// is exact to about 0.1 % at 8 × 8 sub-samples.
#[test]
fn sun_power_does_not_depend_on_the_map_resolution() {
    for model in [SkyModel::SingleScattering, SkyModel::MultipleScattering] {
        for sun_size in [0.1, 0.009_512, 0.0] {
            let desc = SkyDesc { sun_size, sun_elevation: 0.6, sun_rotation: 2.0, ..default_sky(model) };
            let with_sun = integral(&desc.bake().unwrap());
            let without = integral(&SkyDesc { sun_disc: false, ..desc.clone() }.bake().unwrap());
            let sky = Atmosphere::new(&desc);
            let disc = SunDisc::new(&desc, &sky).unwrap();
            let expected = xyz_to_rec709(disc.irradiance());
            let ratio = (with_sun - without) / expected;
            assert!((ratio - Vec3::ONE).abs().max_element() < 0.01, "{model:?} sun size {sun_size}: power ratio {ratio}");
        }
    }
}

/// The brightest texel is where the node's angles put the sun: (cos e sin r, cos e cos r, sin e),
/// within a texel.
#[test]
fn the_sun_is_where_its_angles_say() {
    for (elevation, rotation) in [(0.3f32, 0.0f32), (0.8, 1.0), (1.2, -2.5), (0.05, 4.0)] {
        let desc = SkyDesc { sun_elevation: elevation, sun_rotation: rotation, ..default_sky(SkyModel::MultipleScattering) };
        let map = desc.bake().unwrap();
        let (w, h) = (map.width(), map.height());
        let brightest = (0..w * h).max_by(|&a, &b| map.texel(a % w, a / w).y.total_cmp(&map.texel(b % w, b / w).y)).unwrap();
        let dir = texel_direction((brightest % w) as f32 + 0.5, (brightest / w) as f32 + 0.5, w, h);
        let expected = Vec3::new(elevation.cos() * rotation.sin(), elevation.cos() * rotation.cos(), elevation.sin());
        let texel = PI / h as f32;
        assert!(dir.angle_between(expected) < 1.5 * texel, "({elevation}, {rotation}): brightest at {dir}");
    }
}

/// Single scattering, as in Cycles: below the horizon only the horizon's colour, fading to
/// black at z = -0.4, and no sun; multiple scattering lights the whole sphere (the air
/// between the eye and the ground), and its sun shows down to the Earth's rim.
#[test]
fn below_the_horizon() {
    let single = default_sky(SkyModel::SingleScattering).bake().unwrap();
    let (w, h) = (single.width(), single.height());
    let row_of = |z: f32| ((0.5 + z.asin() / PI) * h as f32) as u32;
    for i in (0..w).step_by(37) {
        assert_eq!(single.texel(i, row_of(-0.45)).truncate(), Vec3::ZERO);
        let just_below = single.texel(i, row_of(-0.01)).truncate();
        let just_above = single.texel(i, row_of(0.01)).truncate();
        assert!(just_below.y > 0.5 * just_above.y && just_below.y < just_above.y, "column {i}: {just_below} below, {just_above} above");
    }
    // A sun whose disc (0.0095 rad across) is wholly below the horizon.
    let low_sun = SkyDesc { sun_elevation: -0.006, ..default_sky(SkyModel::SingleScattering) };
    let with_sun = integral(&low_sun.bake().unwrap());
    let without = integral(&SkyDesc { sun_disc: false, ..low_sun.clone() }.bake().unwrap());
    // The two maps differ in resolution (2048 and 1024 wide), which moves the sky's integral by
    // about 1e-4; a drawn sun at this elevation would add 20 %.
    assert!((with_sun - without).abs().max_element() < 1e-3 * without.max_element(), "a set sun is drawn: {with_sun} vs {without}");

    let multiple = default_sky(SkyModel::MultipleScattering).bake().unwrap();
    let down = multiple.texel(0, 0).truncate();
    assert!(down.min_element() > 0.0, "the air below is dark: {down}");
}

/// The Gauss–Laguerre constants are the 8-node rule's: Σ wᵢ·25·g(25 xᵢ) with g(x) = xᵏ e^{-x}
/// is k! exactly for k < 16; to f32 rounding (the constants' 10 digits) for the low k.
#[test]
fn laguerre_rule_integrates_polynomials_times_an_exponential() {
    let (nodes, weights) = single::laguerre_rule();
    let mut factorial = 1.0f64;
    for k in 0..8 {
        if k > 0 {
            factorial *= k as f64;
        }
        let sum: f64 = nodes
            .iter()
            .zip(weights)
            .map(|(&x, &w)| {
                let x = 25.0 * x as f64;
                25.0 * w as f64 * x.powi(k) * (-x).exp()
            })
            .sum();
        assert!((sum / factorial - 1.0).abs() < 1e-5, "k = {k}: {sum} against {factorial}");
    }
}

/// Bakes are the same whichever the thread count (each texel computed alone).
#[test]
fn bakes_are_deterministic() {
    let desc = SkyDesc { sun_elevation: 0.4, ..default_sky(SkyModel::SingleScattering) };
    let a = desc.bake().unwrap();
    let b = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| desc.bake().unwrap());
    for (i, j) in [(0, 0), (100, 300), (511, 255), (1000, 400)] {
        assert_eq!(a.texel(i, j), b.texel(i, j));
    }
}

/// Preetham: finite everywhere for the turbidity range and any sun (set ones too), brightest
/// around the sun (its circumsolar term), lit below the horizon, and a bad turbidity or sun
/// refused by name.
#[test]
fn preetham_is_finite_brightest_near_the_sun_and_refuses_bad_input() {
    for turbidity in [1.0, 2.2, 10.0] {
        for sun in [Vec3::new(0.0, 1.0, 0.3), Vec3::Z, Vec3::new(1.0, 0.0, -0.2), Vec3::new(0.0, 1.0, 0.0)] {
            let map = PreethamSky { turbidity, sun_direction: sun }.bake().unwrap();
            assert_finite_non_negative(&map, &format!("Preetham turbidity {turbidity}, sun {sun}"));
        }
    }
    let sun = Vec3::new(0.3, 0.8, 0.5).normalize();
    let map = PreethamSky { turbidity: 3.0, sun_direction: sun }.bake().unwrap();
    let (w, h) = (map.width(), map.height());
    let brightest = (0..w * h).max_by(|&a, &b| map.texel(a % w, a / w).y.total_cmp(&map.texel(b % w, b / w).y)).unwrap();
    let dir = texel_direction((brightest % w) as f32 + 0.5, (brightest / w) as f32 + 0.5, w, h);
    assert!(dir.angle_between(sun) < 0.05, "brightest at {dir}, the sun at {sun}");
    // Below the horizon the view's zenith angle is held at the horizon's: never black.
    assert!(map.texel(0, 0).truncate().min_element() > 0.0, "straight down: {}", map.texel(0, 0));
    for (sky, name) in [
        (PreethamSky { turbidity: 0.5, sun_direction: Vec3::Z }, "turbidity"),
        (PreethamSky { turbidity: f32::NAN, sun_direction: Vec3::Z }, "turbidity"),
        (PreethamSky { turbidity: 2.0, sun_direction: Vec3::ZERO }, "sun_direction"),
        (PreethamSky { turbidity: 2.0, sun_direction: Vec3::new(f32::NAN, 0.0, 1.0) }, "sun_direction"),
    ] {
        let message = sky.bake().unwrap_err().to_string();
        assert!(message.contains(name), "{name}: {message}");
    }
}
