//! Scene-building helpers shared by the integration tests.
#![allow(dead_code)]
use dial::{CameraDesc, Component, Layer, LayerKind, Material, SceneDesc};
use glam::Vec3;

pub fn lambert(name: &str, albedo: f32, emission: f32) -> Material {
    Material {
        name: name.into(),
        components: vec![Component {
            weight: 1.0,
            layers: vec![Layer { kind: LayerKind::Reflect, kappa: 0.0, color: Vec3::splat(albedo), ior: 1.5, weight: 1.0, fresnel: false }],
        }],
        emission: Vec3::splat(emission),
        dispersion: 0.0,
        specular_threshold: dial::material::SPECULAR_THRESHOLD,
        camera: Default::default(),
        transparency: 0.0,
        textures: None,
    }
}

/// An icosphere of `subdiv` subdivisions (20·4^subdiv triangles) of radius `r` at the origin.
pub fn icosphere(subdiv: u32, r: f32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (v, f) = dial::testing::unit_icosphere(subdiv);
    (v.iter().map(|p| (*p * r).to_array()).collect(), f)
}

pub use dial::testing::look_at;

pub fn scene(
    positions: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    material_ids: Vec<u32>,
    materials: Vec<Material>,
    camera: CameraDesc,
) -> SceneDesc {
    SceneDesc {
        positions,
        triangles,
        normals: None,
        material_ids,
        materials,
        lights: Vec::new(),
        world: None,
        camera,
        specular_threshold: dial::material::SPECULAR_THRESHOLD,
        transparent_background: false,
        textures: Default::default(),
        environment: None,
        instanced_meshes: Vec::new(),
    }
}

/// A sun of angle 0 (a delta directional light) shining straight down, `strength` W/m².
pub fn sun_straight_down(strength: f32) -> dial::LightDesc {
    dial::LightDesc {
        shape: dial::LightShape::Sun { angle: 0.0 },
        power: Vec3::splat(strength),
        position: Vec3::ZERO,
        direction: Vec3::NEG_Z,
        axis_u: Vec3::X,
        axis_v: Vec3::Y,
    }
}

pub fn layered(name: &str, layers: Vec<Layer>, emission: Vec3) -> Material {
    Material {
        name: name.into(),
        components: vec![Component { weight: 1.0, layers }],
        emission,
        dispersion: 0.0,
        specular_threshold: dial::material::SPECULAR_THRESHOLD,
        camera: Default::default(),
        transparency: 0.0,
        textures: None,
    }
}

pub fn reflect(kappa: f32, color: Vec3) -> Layer {
    Layer { kind: LayerKind::Reflect, kappa, color, ior: 1.5, weight: 1.0, fresnel: false }
}

pub fn glass(kappa: f32, ior: f32) -> Material {
    layered(
        "glass",
        vec![
            Layer { kind: LayerKind::Reflect, kappa, color: Vec3::ONE, ior, weight: 1.0, fresnel: true },
            Layer { kind: LayerKind::Transmit, kappa, color: Vec3::ONE, ior, weight: 1.0, fresnel: false },
        ],
        Vec3::ZERO,
    )
}

/// Triangles and materials added piece by piece.
#[derive(Default)]
pub struct Builder {
    pub positions: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
}

impl Builder {
    pub fn material(&mut self, m: Material) -> u32 {
        self.materials.push(m);
        (self.materials.len() - 1) as u32
    }

    /// A quad with centre c and half-extent vectors u, v (normal u × v).
    pub fn quad(&mut self, c: Vec3, u: Vec3, v: Vec3, material: u32) {
        let b = self.positions.len() as u32;
        for p in [c - u - v, c + u - v, c + u + v, c - u + v] {
            self.positions.push(p.to_array());
        }
        self.triangles.extend([[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        self.material_ids.extend([material, material]);
    }

    pub fn sphere(&mut self, center: Vec3, radius: f32, subdiv: u32, material: u32) {
        let (p, t) = icosphere(subdiv, radius);
        let b = self.positions.len() as u32;
        self.positions.extend(p.iter().map(|q| (Vec3::from(*q) + center).to_array()));
        self.triangles.extend(t.iter().map(|t| [t[0] + b, t[1] + b, t[2] + b]));
        self.material_ids.extend(std::iter::repeat_n(material, t.len()));
    }

    pub fn build(self, camera: CameraDesc) -> SceneDesc {
        scene(self.positions, self.triangles, self.material_ids, self.materials, camera)
    }
}

/// A 2 m Cornell-like box (floor z = 0, ceiling z = 2, open at y = -1 towards the camera)
/// with an emissive quad under the ceiling; returns the builder to add more to.
pub const LIGHT_Z: f32 = 1.98;
pub fn cornell_box() -> Builder {
    let mut b = Builder::default();
    let white = b.material(lambert("white", 0.75, 0.0));
    let red = b.material(layered("red", vec![reflect(0.0, Vec3::new(0.75, 0.15, 0.15))], Vec3::ZERO));
    let green = b.material(layered("green", vec![reflect(0.0, Vec3::new(0.15, 0.75, 0.15))], Vec3::ZERO));
    let light = b.material(lambert("light", 0.0, 12.0));
    b.quad(Vec3::new(0.0, 0.0, 0.0), Vec3::X, Vec3::Y, white);
    b.quad(Vec3::new(0.0, 0.0, 2.0), Vec3::Y, Vec3::X, white);
    b.quad(Vec3::new(0.0, 1.0, 1.0), Vec3::Z, Vec3::X, white);
    b.quad(Vec3::new(-1.0, 0.0, 1.0), Vec3::Y, Vec3::Z, red);
    b.quad(Vec3::new(1.0, 0.0, 1.0), Vec3::Z, Vec3::Y, green);
    b.quad(Vec3::new(0.0, 0.0, LIGHT_Z), Vec3::new(0.0, 0.3, 0.0), Vec3::new(0.3, 0.0, 0.0), light);
    b
}

pub fn cornell_camera() -> CameraDesc {
    let mut c = look_at(Vec3::new(0.0, -3.6, 1.0), Vec3::new(0.0, 0.0, 1.0));
    c.lens = 35.0;
    c
}
