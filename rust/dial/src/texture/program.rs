//! The value of a material input over a surface: the small node graph a Blender user puts
//! between textures and a BSDF input (Image Texture, Mapping, Math, Mix, Color Ramp, Separate
//! and Combine, Invert), compiled by the add-on into a list of operations and evaluated per
//! shading point.
//!
//! Every operation yields one [`Value`]: an RGBA colour or an XYZ vector (w unused) or a
//! scalar (in x), with its derivatives per pixel step in x and y. The derivatives carry the
//! eye ray's footprint from the UV map through Mapping and arithmetic to the image lookups,
//! which read the mip level of that size ([`super::image::Image::lookup`]); operations that are
//! not linear pass zero derivatives on (their lookups then read level 0, which the passes'
//! pixel jitter still averages). An operation reads only earlier results, so a program is
//! evaluated front to back in one sweep and cannot loop.
use super::image::{Extension, Image, Interpolation};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};

/// Index of an earlier operation's result.
pub type Reg = u16;

/// Most operations one program may hold (a guard against absurd graphs, not a typical size).
pub const MAX_OPS: usize = 4096;

/// A value and its derivatives per pixel step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Value {
    pub v: Vec4,
    pub dx: Vec4,
    pub dy: Vec4,
}

impl Value {
    pub fn constant(v: Vec4) -> Value {
        Value { v, dx: Vec4::ZERO, dy: Vec4::ZERO }
    }

    fn map(self, f: impl Fn(Vec4) -> Vec4) -> Value {
        Value::constant(f(self.v))
    }
}

/// What a shading point offers the texture coordinates and attributes.
#[derive(Clone, Copy, Debug, Default)]
pub struct ShadingInputs<'a> {
    /// Each UV map's (u, v, 0, 0) at the point, with its derivatives.
    pub uv: &'a [Value],
    /// Each colour attribute's RGBA at the point (linear).
    pub colors: &'a [Vec4],
    /// Each tangent map's interpolated tangent (xyz, world space) and bitangent sign (w).
    pub tangents: &'a [Vec4],
    /// The interpolated shading normal (world space, unit) a normal map perturbs.
    pub normal: Vec3,
    /// Each UV map's surface gradients (∇u, ∇v): how u and v change per metre along the
    /// surface (world space, in the triangle's plane), which a Bump node's height is
    /// differentiated through; empty where no Bump is evaluated.
    pub uv_gradients: &'a [(Vec3, Vec3)],
    /// An instanced triangle's object axes for normals (the columns of its instance's
    /// inverse transpose, up to scale), which an Object-space Normal Map reads in place of
    /// its axis attributes; None for the scene's own triangles, whose axes those attributes hold.
    pub object_axes: Option<Mat3>,
}

/// The space a Normal Map node's colour is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NormalSpace {
    /// Tangent space of this tangent map (Blender's MikkTSpace tangents of a UV map).
    Tangent(u32),
    World,
    /// The object's space: these three colour attributes hold, per corner, the world-space
    /// images of the object's x, y and z axes under its normal matrix (the add-on writes
    /// them for every instance), which take an object-space normal to world space.
    Object([u32; 3]),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MathOp {
    Add,
    Subtract,
    Multiply,
    Divide,
    MultiplyAdd,
    Power,
    Logarithm,
    Sqrt,
    InverseSqrt,
    Absolute,
    Exponent,
    Minimum,
    Maximum,
    LessThan,
    GreaterThan,
    Sign,
    Compare,
    Round,
    Floor,
    Ceil,
    Truncate,
    Fraction,
    Modulo,
    FlooredModulo,
    Wrap,
    Snap,
    PingPong,
    Sine,
    Cosine,
    Tangent,
    Arcsine,
    Arccosine,
    Arctangent,
    Arctan2,
    Radians,
    Degrees,
}

/// The Mix node's (and MixRGB's) blending modes, as Cycles computes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Blend {
    Mix,
    Darken,
    Multiply,
    Burn,
    Lighten,
    Screen,
    Dodge,
    Add,
    Overlay,
    Subtract,
    Divide,
    Difference,
    Exclusion,
    LinearLight,
    SoftLight,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RampInterpolation {
    Constant,
    Linear,
    Ease,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ColorRamp {
    /// (position, colour) sorted by position.
    pub stops: Vec<(f32, Vec4)>,
    pub interpolation: RampInterpolation,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Constant(Vec4),
    /// The UV map of this index in `ShadingInputs::uv`.
    Uv(u32),
    /// The colour attribute of this index in `ShadingInputs::colors`.
    Attribute(u32),
    /// An affine map of a vector (Blender's Mapping node, its type folded in by the add-on:
    /// Point and Texture translate, Vector does not, Normal is normalised afterwards).
    Mapping {
        vector: Reg,
        matrix: Mat4,
        translate: bool,
        normalize: bool,
    },
    /// An image lookup at the vector's (x, y): RGBA, straight alpha.
    Image {
        vector: Reg,
        image: u32,
        interpolation: Interpolation,
        extension: Extension,
    },
    /// A UDIM image: the tile numbered 1001 + ⌊u⌋ + 10 ⌊v⌋ (0 ≤ u < 10, v ≥ 0), looked up at the
    /// fractional part of (u, v); transparent black where the image has no such tile.
    /// `tiles`: (tile number, image index), sorted by number.
    TiledImage {
        vector: Reg,
        tiles: Vec<(u32, u32)>,
        interpolation: Interpolation,
        extension: Extension,
    },
    /// Scalar maths on the inputs' x.
    Math {
        op: MathOp,
        a: Reg,
        b: Reg,
        c: Reg,
        clamp: bool,
    },
    /// Colours blended by factor (x of `factor`); alpha is a's.
    Mix {
        blend: Blend,
        factor: Reg,
        a: Reg,
        b: Reg,
        clamp_factor: bool,
        clamp_result: bool,
    },
    /// Scalar interpolation between two values or vectors: a + (b − a)·factor, per channel.
    Lerp {
        factor: Reg,
        a: Reg,
        b: Reg,
        clamp_factor: bool,
    },
    Ramp {
        factor: Reg,
        ramp: ColorRamp,
    },
    /// One channel (0..3) as a scalar: Separate RGB/XYZ, an image's Alpha output.
    Channel {
        input: Reg,
        channel: u8,
    },
    /// A vector or colour from three scalars (alpha 1).
    Combine {
        x: Reg,
        y: Reg,
        z: Reg,
    },
    /// (1 − factor)·c + factor·(1 − c) on RGB.
    Invert {
        factor: Reg,
        color: Reg,
    },
    /// The mean of RGB weighted by Rec. 709 luminance: a colour plugged into a scalar input.
    Luminance(Reg),
    /// Per-component vector maths on xyz (Vector Math).
    VectorMath {
        op: VectorOp,
        a: Reg,
        b: Reg,
    },
    /// Blender's Normal Map node (Cycles' svm_node_normal_map): the shading normal from a
    /// colour (2c − 1 in tangent or world space), blended towards the interpolated normal by
    /// `strength` (x); a unit world-space vector.
    NormalMap {
        color: Reg,
        strength: Reg,
        space: NormalSpace,
    },
    /// Blender's Bump node (Cycles' svm_node_bump): the normal tilted by the surface gradient
    /// ∇h of `height` (x) times `distance` (x, negated by `invert`), n' = normalize(n − d ∇h),
    /// then blended towards n by `strength` (x); n is the earlier op `normal` (a normal map
    /// under the bump) or the interpolated normal. ∇h is found by central differences along
    /// the surface, the height's graph evaluated again at UVs moved by a sixteenth of a texel of
    /// the finest image it reads ([`Program::eval`]): the same gradient for every ray, where
    /// Cycles differentiates over the camera ray's pixel footprint.
    Bump {
        height: Reg,
        strength: Reg,
        distance: Reg,
        normal: Option<Reg>,
        invert: bool,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VectorOp {
    Add,
    Subtract,
    Multiply,
    Divide,
    /// a × b.x
    Scale,
    Minimum,
    Maximum,
}

/// A material's compiled input graphs: one list of operations, whose results the material's
/// textured inputs name by index.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    ops: Vec<Op>,
}

impl Program {
    /// Checks that every operation reads only earlier ones and that the program is not empty
    /// or absurdly long; `images` and the UV and attribute counts are checked by the scene.
    pub fn new(ops: Vec<Op>) -> Result<Program, String> {
        if ops.is_empty() || ops.len() > MAX_OPS {
            return Err(format!("a texture program needs 1 to {MAX_OPS} operations, not {}", ops.len()));
        }
        for (i, op) in ops.iter().enumerate() {
            if let Some(r) = op.reads().into_iter().find(|&r| r as usize >= i) {
                return Err(format!("operation {i} ({op:?}) reads {r}, which is not an earlier operation"));
            }
            if let Op::Ramp { ramp, .. } = op {
                if ramp.stops.is_empty() || ramp.stops.windows(2).any(|w| w[0].0.is_nan() || w[1].0.is_nan() || w[0].0 > w[1].0) {
                    return Err(format!("operation {i}: a colour ramp needs stops in increasing position"));
                }
            }
            if let Op::TiledImage { tiles, .. } = op {
                if tiles.is_empty() || tiles.windows(2).any(|w| w[0].0 >= w[1].0) || tiles.iter().any(|t| t.0 < 1001) {
                    return Err(format!("operation {i}: UDIM tiles need numbers from 1001 up, each once, in increasing order"));
                }
            }
        }
        Ok(Program { ops })
    }

    pub fn ops(&self) -> &[Op] {
        &self.ops
    }

    /// Every operation's value at a shading point, in order (a material reads the ones its
    /// inputs are bound to); `scratch` is reused between calls. A non-finite result (a power
    /// overflowing, say) is read as 0 by what follows.
    pub fn eval<'s>(&self, inputs: &ShadingInputs, images: &[Image], scratch: &'s mut Vec<Value>) -> &'s [Value] {
        self.eval_first(self.ops.len(), inputs, images, scratch)
    }

    /// The values of the first `count` operations (`eval`, stopped there: what one bound
    /// input needs).
    pub fn eval_first<'s>(&self, count: usize, inputs: &ShadingInputs, images: &[Image], scratch: &'s mut Vec<Value>) -> &'s [Value] {
        scratch.clear();
        for op in &self.ops[..count] {
            let value = match op {
                Op::Bump { height, strength, distance, normal, invert } => {
                    let at = |reg: &Reg| scratch[*reg as usize];
                    let n = normal.map_or(inputs.normal, |r| at(&r).v.truncate().try_normalize().unwrap_or(inputs.normal));
                    let d = if *invert { -at(distance).v.x } else { at(distance).v.x };
                    let gradient = self.height_gradient(*height, inputs, images);
                    Value::constant(bump(n, gradient * d, at(strength).v.x).extend(0.0))
                }
                _ => op.eval(scratch, inputs, images),
            };
            let finite = value.v.is_finite() && value.dx.is_finite() && value.dy.is_finite();
            scratch.push(if finite { value } else { Value::default() });
        }
        scratch
    }

    /// The surface gradient of operation `height`'s x (world space, per metre) at the shading
    /// point, by central differences along two directions of the tangent plane; zero without
    /// UV gradients.
    fn height_gradient(&self, height: Reg, inputs: &ShadingInputs, images: &[Image]) -> Vec3 {
        let fastest = inputs.uv_gradients.iter().map(|(du, dv)| du.length().max(dv.length())).fold(0.0f32, f32::max);
        if inputs.uv_gradients.len() != inputs.uv.len() || !(fastest > 0.0 && fastest.is_finite()) {
            return Vec3::ZERO;
        }
        let texels = self.ops[..=height as usize]
            .iter()
            .filter_map(|op| if let Op::Image { image, .. } = op { images.get(*image as usize) } else { None })
            .map(|image| image.width().max(image.height()))
            .max()
            .unwrap_or(1000);
        // A sixteenth of a texel of the finest image in uv, as a distance along the surface:
        // small enough to give an interpolated image's own derivative (Linear: piecewise
        // bilinear, as Cycles shades it) but at the texel's edges.
        let step = TEXEL_FRACTION / texels as f32 / fastest;
        let frame = crate::math::Frame::from_normal(inputs.normal);
        let (t1, t2) = (frame.s, frame.t);
        let mut scratch = Vec::with_capacity(height as usize + 1);
        let mut h_at = |offset: Vec3| {
            let uv: Vec<Value> = inputs
                .uv
                .iter()
                .zip(inputs.uv_gradients)
                .map(|(v, (du, dv))| Value { v: v.v + Vec4::new(du.dot(offset), dv.dot(offset), 0.0, 0.0), ..*v })
                .collect();
            let shifted = ShadingInputs { uv: &uv, ..*inputs };
            self.eval_first(height as usize + 1, &shifted, images, &mut scratch)[height as usize].v.x
        };
        let mut gradient = Vec3::ZERO;
        for t in [t1, t2] {
            gradient += t * (h_at(t * step) - h_at(-t * step)) / (2.0 * step);
        }
        gradient
    }

    /// Whether every result is the same over the whole surface: the program reads no UV map,
    /// colour attribute or image (a graph of Value, RGB and Math nodes alone).
    pub fn is_constant(&self) -> bool {
        !self.ops.iter().any(|op| matches!(op, Op::Uv(_) | Op::Attribute(_) | Op::Image { .. } | Op::TiledImage { .. }))
    }

    /// Whether the program holds a Bump node (which needs the UV maps' surface gradients).
    pub fn has_bump(&self) -> bool {
        self.ops.iter().any(|op| matches!(op, Op::Bump { .. }))
    }

    /// The largest tangent map index the program reads.
    pub fn tangent_maps(&self) -> Option<u32> {
        self.ops.iter().filter_map(|op| if let Op::NormalMap { space: NormalSpace::Tangent(k), .. } = op { Some(*k) } else { None }).max()
    }

    /// The largest UV map and attribute index the program reads and every image it looks up.
    pub fn uses(&self) -> (Option<u32>, Option<u32>, Vec<u32>) {
        let uv = self.ops.iter().filter_map(|op| if let Op::Uv(i) = op { Some(*i) } else { None }).max();
        let attribute = self
            .ops
            .iter()
            .flat_map(|op| match op {
                Op::Attribute(i) => vec![*i],
                Op::NormalMap { space: NormalSpace::Object(axes), .. } => axes.to_vec(),
                _ => vec![],
            })
            .max();
        let images = self
            .ops
            .iter()
            .flat_map(|op| match op {
                Op::Image { image, .. } => vec![*image],
                Op::TiledImage { tiles, .. } => tiles.iter().map(|t| t.1).collect(),
                _ => vec![],
            })
            .collect();
        (uv, attribute, images)
    }
}

impl Op {
    fn reads(&self) -> Vec<Reg> {
        match self {
            Op::Constant(_) | Op::Uv(_) | Op::Attribute(_) => vec![],
            Op::Mapping { vector, .. } | Op::Image { vector, .. } | Op::TiledImage { vector, .. } => vec![*vector],
            Op::Math { a, b, c, .. } => vec![*a, *b, *c],
            Op::Mix { factor, a, b, .. } | Op::Lerp { factor, a, b, .. } => vec![*factor, *a, *b],
            Op::Ramp { factor, .. } => vec![*factor],
            Op::Channel { input, .. } | Op::Luminance(input) => vec![*input],
            Op::Combine { x, y, z } => vec![*x, *y, *z],
            Op::Invert { factor, color } => vec![*factor, *color],
            Op::VectorMath { a, b, .. } => vec![*a, *b],
            Op::NormalMap { color, strength, .. } => vec![*color, *strength],
            Op::Bump { height, strength, distance, normal, .. } => [*height, *strength, *distance].into_iter().chain(*normal).collect(),
        }
    }

    fn eval(&self, r: &[Value], inputs: &ShadingInputs, images: &[Image]) -> Value {
        let at = |reg: &Reg| r[*reg as usize];
        match self {
            Op::Constant(v) => Value::constant(*v),
            Op::Uv(i) => inputs.uv.get(*i as usize).copied().unwrap_or_default(),
            Op::Attribute(i) => Value::constant(inputs.colors.get(*i as usize).copied().unwrap_or(Vec4::ZERO)),
            Op::Mapping { vector, matrix, translate, normalize } => mapping(at(vector), matrix, *translate, *normalize),
            Op::Image { vector, image, interpolation, extension } => {
                let p = at(vector);
                let Some(image) = images.get(*image as usize) else { return Value::default() };
                Value::constant(image.lookup(
                    p.v.truncate().truncate(),
                    p.dx.truncate().truncate(),
                    p.dy.truncate().truncate(),
                    *interpolation,
                    *extension,
                ))
            }
            Op::TiledImage { vector, tiles, interpolation, extension } => {
                let p = at(vector);
                let uv = p.v.truncate().truncate();
                let cell = uv.floor();
                if !(0.0..10.0).contains(&cell.x) || cell.y < 0.0 || cell.y > 1e6 {
                    return Value::default();
                }
                let number = 1001 + cell.x as u32 + 10 * cell.y as u32;
                let Ok(k) = tiles.binary_search_by_key(&number, |t| t.0) else { return Value::default() };
                let Some(image) = images.get(tiles[k].1 as usize) else { return Value::default() };
                let (dx, dy) = (p.dx.truncate().truncate(), p.dy.truncate().truncate());
                Value::constant(image.lookup(uv - cell, dx, dy, *interpolation, *extension))
            }
            Op::Math { op, a, b, c, clamp } => math(*op, at(a), at(b), at(c), *clamp),
            Op::Mix { blend, factor, a, b, clamp_factor, clamp_result } => {
                let t = if *clamp_factor { at(factor).v.x.clamp(0.0, 1.0) } else { at(factor).v.x };
                let mut out = mix(*blend, t, at(a).v.truncate(), at(b).v.truncate());
                if *clamp_result {
                    out = out.clamp(Vec3::ZERO, Vec3::ONE);
                }
                Value::constant(out.extend(at(a).v.w))
            }
            Op::Lerp { factor, a, b, clamp_factor } => {
                let t = if *clamp_factor { at(factor).v.x.clamp(0.0, 1.0) } else { at(factor).v.x };
                let (a, b) = (at(a), at(b));
                // Linear in a and b for a given factor: their derivatives carry through.
                Value { v: a.v.lerp(b.v, t), dx: a.dx.lerp(b.dx, t), dy: a.dy.lerp(b.dy, t) }
            }
            Op::Ramp { factor, ramp } => Value::constant(ramp.at(at(factor).v.x)),
            Op::Channel { input, channel } => {
                let i = (*channel as usize).min(3);
                let x = at(input);
                Value { v: Vec4::new(x.v[i], 0.0, 0.0, 1.0), dx: Vec4::X * x.dx[i], dy: Vec4::X * x.dy[i] }
            }
            Op::Combine { x, y, z } => {
                let (x, y, z) = (at(x), at(y), at(z));
                Value {
                    v: Vec4::new(x.v.x, y.v.x, z.v.x, 1.0),
                    dx: Vec4::new(x.dx.x, y.dx.x, z.dx.x, 0.0),
                    dy: Vec4::new(x.dy.x, y.dy.x, z.dy.x, 0.0),
                }
            }
            Op::Invert { factor, color } => {
                let (t, c) = (at(factor).v.x, at(color).v);
                Value::constant((c.truncate() * (1.0 - t) + (Vec3::ONE - c.truncate()) * t).extend(c.w))
            }
            Op::Luminance(input) => at(input).map(|c| Vec4::new(c.truncate().dot(LUMA), 0.0, 0.0, 1.0)),
            Op::VectorMath { op, a, b } => vector_math(*op, at(a), at(b)),
            Op::NormalMap { color, strength, space } => {
                Value::constant(normal_map(at(color).v.truncate(), at(strength).v.x, *space, inputs).extend(0.0))
            }
            // Evaluated by `Program::eval_first`, which can evaluate the height again.
            Op::Bump { .. } => Value::default(),
        }
    }
}

/// The Bump node's difference step, in texels of the finest image its height reads.
const TEXEL_FRACTION: f32 = 1.0 / 16.0;

/// Cycles' bump: `n` tilted against `scaled_gradient` (distance × ∇h) and blended back to `n`
/// by `strength`; `n` where the result degenerates.
fn bump(n: Vec3, scaled_gradient: Vec3, strength: f32) -> Vec3 {
    let Some(tilted) = (n - scaled_gradient).try_normalize() else { return n };
    let strength = strength.max(0.0);
    (tilted * strength + n * (1.0 - strength)).try_normalize().unwrap_or(n)
}

/// The normal a Normal Map node gives; the interpolated normal where the map's frame is
/// degenerate (a zero tangent: no UV map there).
fn normal_map(color: Vec3, strength: f32, space: NormalSpace, inputs: &ShadingInputs) -> Vec3 {
    let n = inputs.normal;
    let c = color * 2.0 - Vec3::ONE;
    let mapped = match space {
        NormalSpace::World => c,
        NormalSpace::Object(axes) => match inputs.object_axes {
            Some(m) => m * c,
            None => {
                let axis = |k: u32| inputs.colors.get(k as usize).map_or(Vec3::ZERO, |a| a.truncate());
                axis(axes[0]) * c.x + axis(axes[1]) * c.y + axis(axes[2]) * c.z
            }
        },
        NormalSpace::Tangent(k) => {
            let Some(t) = inputs.tangents.get(k as usize) else { return n };
            // The tangent made orthogonal to the interpolated normal (Gram-Schmidt).
            let Some(tangent) = (t.truncate() - n * n.dot(t.truncate())).try_normalize() else { return n };
            let bitangent = n.cross(tangent) * if t.w < 0.0 { -1.0 } else { 1.0 };
            tangent * c.x + bitangent * c.y + n * c.z
        }
    };
    let Some(mapped) = mapped.try_normalize() else { return n };
    (n + (mapped - n) * strength.max(0.0)).try_normalize().unwrap_or(n)
}

/// Rec. 709 luminance weights (Blender's default scene-linear space).
const LUMA: Vec3 = Vec3::new(0.2126, 0.7152, 0.0722);

fn mapping(p: Value, m: &Mat4, translate: bool, normalize: bool) -> Value {
    let v = if translate { m.transform_point3(p.v.truncate()) } else { m.transform_vector3(p.v.truncate()) };
    if normalize {
        return Value::constant(v.normalize_or_zero().extend(0.0));
    }
    let linear = |d: Vec4| m.transform_vector3(d.truncate()).extend(0.0);
    Value { v: v.extend(0.0), dx: linear(p.dx), dy: linear(p.dy) }
}

fn vector_math(op: VectorOp, a: Value, b: Value) -> Value {
    let (x, y) = (a.v.truncate(), b.v.truncate());
    let xyz = |v: Vec4| v.truncate();
    let with = |v: Vec3, dx: Vec3, dy: Vec3| Value { v: v.extend(a.v.w), dx: dx.extend(0.0), dy: dy.extend(0.0) };
    match op {
        VectorOp::Add => with(x + y, xyz(a.dx) + xyz(b.dx), xyz(a.dy) + xyz(b.dy)),
        VectorOp::Subtract => with(x - y, xyz(a.dx) - xyz(b.dx), xyz(a.dy) - xyz(b.dy)),
        VectorOp::Multiply => with(x * y, xyz(a.dx) * y + x * xyz(b.dx), xyz(a.dy) * y + x * xyz(b.dy)),
        VectorOp::Scale => with(x * y.x, xyz(a.dx) * y.x + x * b.dx.x, xyz(a.dy) * y.x + x * b.dy.x),
        // Blender's safe division: 0 where the divisor is.
        VectorOp::Divide => {
            let safe = |p: f32, q: f32| if q != 0.0 { p / q } else { 0.0 };
            with(Vec3::new(safe(x.x, y.x), safe(x.y, y.y), safe(x.z, y.z)), Vec3::ZERO, Vec3::ZERO)
        }
        VectorOp::Minimum => with(x.min(y), Vec3::ZERO, Vec3::ZERO),
        VectorOp::Maximum => with(x.max(y), Vec3::ZERO, Vec3::ZERO),
    }
}

fn math(op: MathOp, a: Value, b: Value, c: Value, clamp: bool) -> Value {
    let (x, y, z) = (a.v.x, b.v.x, c.v.x);
    // Derivatives where the operation is linear or a product; none elsewhere.
    let (value, dx, dy) = match op {
        MathOp::Add => (x + y, a.dx.x + b.dx.x, a.dy.x + b.dy.x),
        MathOp::Subtract => (x - y, a.dx.x - b.dx.x, a.dy.x - b.dy.x),
        MathOp::Multiply => (x * y, a.dx.x * y + x * b.dx.x, a.dy.x * y + x * b.dy.x),
        MathOp::MultiplyAdd => (x * y + z, a.dx.x * y + x * b.dx.x + c.dx.x, a.dy.x * y + x * b.dy.x + c.dy.x),
        MathOp::Divide if y != 0.0 => (x / y, (a.dx.x * y - x * b.dx.x) / (y * y), (a.dy.x * y - x * b.dy.x) / (y * y)),
        _ => (scalar_math(op, x, y, z), 0.0, 0.0),
    };
    let value = if clamp { value.clamp(0.0, 1.0) } else { value };
    let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
    Value { v: Vec4::new(finite(value), 0.0, 0.0, 1.0), dx: Vec4::X * finite(dx), dy: Vec4::X * finite(dy) }
}

/// Blender's Math node (Cycles' svm_math): its safe variants, 0 where Blender gives 0.
fn scalar_math(op: MathOp, x: f32, y: f32, z: f32) -> f32 {
    let safe_div = |a: f32, b: f32| if b != 0.0 { a / b } else { 0.0 };
    match op {
        MathOp::Add => x + y,
        MathOp::Subtract => x - y,
        MathOp::Multiply => x * y,
        MathOp::Divide => safe_div(x, y),
        MathOp::MultiplyAdd => x * y + z,
        MathOp::Power => safe_power(x, y),
        MathOp::Logarithm => {
            if x > 0.0 && y > 0.0 {
                safe_div(x.ln(), y.ln())
            } else {
                0.0
            }
        }
        MathOp::Sqrt => {
            if x > 0.0 {
                x.sqrt()
            } else {
                0.0
            }
        }
        MathOp::InverseSqrt => {
            if x > 0.0 {
                1.0 / x.sqrt()
            } else {
                0.0
            }
        }
        MathOp::Absolute => x.abs(),
        MathOp::Exponent => x.exp(),
        MathOp::Minimum => x.min(y),
        MathOp::Maximum => x.max(y),
        MathOp::LessThan => (x < y) as u8 as f32,
        MathOp::GreaterThan => (x > y) as u8 as f32,
        MathOp::Sign => {
            if x == 0.0 {
                0.0
            } else {
                x.signum()
            }
        }
        MathOp::Compare => ((x - y).abs() <= z.max(1e-5)) as u8 as f32,
        MathOp::Round => (x + 0.5).floor(),
        MathOp::Floor => x.floor(),
        MathOp::Ceil => x.ceil(),
        MathOp::Truncate => x.trunc(),
        MathOp::Fraction => x - x.floor(),
        MathOp::Modulo => {
            if y != 0.0 {
                x % y
            } else {
                0.0
            }
        }
        MathOp::FlooredModulo => {
            if y != 0.0 {
                x - (x / y).floor() * y
            } else {
                0.0
            }
        }
        MathOp::Wrap => wrap(x, y, z),
        MathOp::Snap => {
            if y != 0.0 {
                (x / y).floor() * y
            } else {
                0.0
            }
        }
        MathOp::PingPong => {
            if y != 0.0 {
                (wrap(x - y, 2.0 * y, 0.0) - y).abs()
            } else {
                0.0
            }
        }
        MathOp::Sine => x.sin(),
        MathOp::Cosine => x.cos(),
        MathOp::Tangent => x.tan(),
        MathOp::Arcsine => x.clamp(-1.0, 1.0).asin(),
        MathOp::Arccosine => x.clamp(-1.0, 1.0).acos(),
        MathOp::Arctangent => x.atan(),
        MathOp::Arctan2 => x.atan2(y),
        MathOp::Radians => x.to_radians(),
        MathOp::Degrees => x.to_degrees(),
    }
}

/// Blender's safe power: 0 for a negative base with a non-integer exponent.
fn safe_power(x: f32, y: f32) -> f32 {
    if x < 0.0 && y.fract() != 0.0 {
        0.0
    } else {
        x.powf(y)
    }
}

/// Blender's wrap(value, max, min): value wrapped into [min, max).
fn wrap(value: f32, max: f32, min: f32) -> f32 {
    let range = max - min;
    if range != 0.0 {
        value - range * ((value - min) / range).floor()
    } else {
        min
    }
}

/// Cycles' svm_mix for factor t (per channel where the mode is per channel).
fn mix(blend: Blend, t: f32, a: Vec3, b: Vec3) -> Vec3 {
    let tm = 1.0 - t;
    let per_channel = |f: fn(f32, f32, f32) -> f32| Vec3::new(f(t, a.x, b.x), f(t, a.y, b.y), f(t, a.z, b.z));
    match blend {
        Blend::Mix => a * tm + b * t,
        Blend::Darken => a * tm + a.min(b) * t,
        Blend::Lighten => a * tm + a.max(b) * t,
        Blend::Multiply => a * (Vec3::splat(tm) + b * t),
        Blend::Screen => Vec3::ONE - (Vec3::splat(tm) + (Vec3::ONE - b) * t) * (Vec3::ONE - a),
        Blend::Add => a + b * t,
        Blend::Subtract => a - b * t,
        Blend::Divide => per_channel(|t, a, b| if b != 0.0 { (1.0 - t) * a + t * a / b } else { a }),
        Blend::Difference => a * tm + (a - b).abs() * t,
        Blend::Exclusion => (a * tm + (a + b - 2.0 * a * b) * t).max(Vec3::ZERO),
        Blend::Overlay => {
            per_channel(|t, a, b| if a < 0.5 { a * (1.0 - t + 2.0 * t * b) } else { 1.0 - (1.0 - t + 2.0 * t * (1.0 - b)) * (1.0 - a) })
        }
        Blend::Dodge => per_channel(|t, a, b| {
            if a == 0.0 {
                return a;
            }
            let d = 1.0 - t * b;
            if d <= 0.0 {
                1.0
            } else {
                (a / d).min(1.0)
            }
        }),
        Blend::Burn => per_channel(|t, a, b| {
            let d = 1.0 - t + t * b;
            if d <= 0.0 {
                0.0
            } else {
                (1.0 - (1.0 - a) / d).clamp(0.0, 1.0)
            }
        }),
        Blend::LinearLight => per_channel(|t, a, b| if b > 0.5 { a + t * (2.0 * (b - 0.5)) } else { a + t * (2.0 * b - 1.0) }),
        Blend::SoftLight => {
            let screen = Vec3::ONE - (Vec3::ONE - b) * (Vec3::ONE - a);
            a * tm + ((Vec3::ONE - a) * b * a + a * screen) * t
        }
    }
}

impl ColorRamp {
    /// The ramp's colour at `x` (clamped to its first and last stops).
    pub fn at(&self, x: f32) -> Vec4 {
        let stops = &self.stops;
        let x = if x.is_finite() { x } else { 0.0 };
        let next = stops.partition_point(|s| s.0 <= x);
        if next == 0 {
            return stops[0].1;
        }
        if next == stops.len() {
            return stops[next - 1].1;
        }
        let ((x0, c0), (x1, c1)) = (stops[next - 1], stops[next]);
        let t = if x1 > x0 { (x - x0) / (x1 - x0) } else { 0.0 };
        match self.interpolation {
            RampInterpolation::Constant => c0,
            RampInterpolation::Linear => c0.lerp(c1, t),
            RampInterpolation::Ease => c0.lerp(c1, t * t * (3.0 - 2.0 * t)),
        }
    }
}

/// (x, y) with [e1·e1 e1·e2; e1·e2 e2·e2] (x, y) = (r1, r2): the weights of a triangle's
/// edges e1, e2 whose dot products with them are r1, r2 (a point's barycentric step, or a
/// gradient in the triangle's plane); None for a degenerate triangle.
pub fn solve_edge_gram(e1: Vec3, e2: Vec3, r1: f32, r2: f32) -> Option<(f32, f32)> {
    let (a11, a12, a22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = a11 * a22 - a12 * a12;
    if det.is_nan() || det.abs() <= 1e-30 {
        return None;
    }
    Some(((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det))
}

/// A UV map's value and derivatives at barycentrics (b1, b2) of a triangle whose corners have
/// texture coordinates `uv` and whose position differentials per pixel step are `dpdx`,
/// `dpdy` (zero for points no camera ray found): the uv Jacobian from the triangle's edges.
pub fn uv_at(uv: [Vec2; 3], b1: f32, b2: f32, edges: (Vec3, Vec3), dpdx: Vec3, dpdy: Vec3) -> Value {
    let value = crate::math::interpolate_corners(uv[0], uv[1], uv[2], b1, b2);
    // Position differentials in barycentric terms: dp = e1·db1 + e2·db2, least squares.
    let (e1, e2) = edges;
    let duv = |dp: Vec3| {
        if !dp.is_finite() {
            return Vec2::ZERO;
        }
        let Some((db1, db2)) = solve_edge_gram(e1, e2, e1.dot(dp), e2.dot(dp)) else { return Vec2::ZERO };
        let d = (uv[1] - uv[0]) * db1 + (uv[2] - uv[0]) * db2;
        if d.is_finite() {
            d
        } else {
            Vec2::ZERO
        }
    };
    let extend = |v: Vec2| v.extend(0.0).extend(0.0);
    Value { v: extend(value), dx: extend(duv(dpdx)), dy: extend(duv(dpdy)) }
}

#[cfg(test)]
mod tests {
    use super::super::image::Texels;
    use super::*;

    fn run(ops: Vec<Op>, inputs: &ShadingInputs, images: &[Image]) -> Value {
        *Program::new(ops).unwrap().eval(inputs, images, &mut Vec::new()).last().unwrap()
    }

    fn scalar(x: f32) -> Op {
        Op::Constant(Vec4::new(x, 0.0, 0.0, 1.0))
    }

    #[test]
    fn a_bump_tilts_the_normal_against_the_heights_surface_gradient() {
        // h = 0.3 u + 0.1 v² on a plane where u grows 2 per metre along x and v 1 along y:
        // ∇h = (0.6, 0.2 v, 0) at the point (v = 0.5: 0.1). Bump: normalize(n − d ∇h), then
        // mixed back to n by the strength.
        let ops = vec![
            Op::Uv(0),
            Op::Channel { input: 0, channel: 0 },
            Op::Channel { input: 0, channel: 1 },
            scalar(0.3),
            Op::Math { op: MathOp::Multiply, a: 1, b: 3, c: 1, clamp: false },
            Op::Math { op: MathOp::Multiply, a: 2, b: 2, c: 2, clamp: false },
            scalar(0.1),
            Op::Math { op: MathOp::MultiplyAdd, a: 5, b: 6, c: 4, clamp: false },
            scalar(1.0),
            scalar(2.5),
            Op::Bump { height: 7, strength: 8, distance: 9, normal: None, invert: false },
        ];
        let uv = [Value::constant(Vec4::new(0.2, 0.5, 0.0, 0.0))];
        let gradients = [(Vec3::X * 2.0, Vec3::Y)];
        let inputs = ShadingInputs { uv: &uv, normal: Vec3::Z, uv_gradients: &gradients, ..Default::default() };
        let n = run(ops.clone(), &inputs, &[]).v.truncate();
        let expected = (Vec3::Z - Vec3::new(0.6, 0.1, 0.0) * 2.5).normalize();
        assert!((n - expected).length() < 1e-3, "{n} vs {expected}");
        // Inverted, the tilt turns the other way; at strength 0.5, halfway back to n; without
        // UV gradients (no UV map), the normal is untouched.
        let mut inverted = ops.clone();
        inverted[10] = Op::Bump { height: 7, strength: 8, distance: 9, normal: None, invert: true };
        let flipped = (Vec3::Z + Vec3::new(0.6, 0.1, 0.0) * 2.5).normalize();
        assert!((run(inverted, &inputs, &[]).v.truncate() - flipped).length() < 1e-3);
        let mut half = ops.clone();
        half[8] = scalar(0.5);
        let halfway = (expected * 0.5 + Vec3::Z * 0.5).normalize();
        assert!((run(half, &inputs, &[]).v.truncate() - halfway).length() < 1e-3);
        let flat = ShadingInputs { uv: &uv, normal: Vec3::Z, ..Default::default() };
        assert_eq!(run(ops, &flat, &[]).v.truncate(), Vec3::Z);
    }

    #[test]
    fn programs_read_only_earlier_operations() {
        assert!(Program::new(vec![]).is_err());
        assert!(Program::new(vec![Op::Luminance(0)]).is_err());
        assert!(Program::new(vec![scalar(1.0), Op::Math { op: MathOp::Add, a: 0, b: 2, c: 0, clamp: false }]).is_err());
        let ramp = ColorRamp { stops: vec![(0.5, Vec4::ONE), (0.2, Vec4::ZERO)], interpolation: RampInterpolation::Linear };
        assert!(Program::new(vec![scalar(0.3), Op::Ramp { factor: 0, ramp }]).is_err());
        assert!(Program::new(vec![scalar(1.0), Op::Math { op: MathOp::Add, a: 0, b: 0, c: 0, clamp: false }]).is_ok());
    }

    #[test]
    fn maths_follows_blenders_safe_rules_and_clamps() {
        let cases = [
            (MathOp::Divide, 1.0, 0.0, 0.0),
            (MathOp::Power, -2.0, 0.5, 0.0),
            (MathOp::Power, -2.0, 2.0, 4.0),
            (MathOp::Sqrt, -1.0, 0.0, 0.0),
            (MathOp::Logarithm, 8.0, 2.0, 3.0),
            (MathOp::FlooredModulo, -1.0, 3.0, 2.0),
            (MathOp::Modulo, -1.0, 3.0, -1.0),
            (MathOp::Snap, 1.7, 0.5, 1.5),
            (MathOp::PingPong, 3.0, 2.0, 1.0),
            (MathOp::Round, 2.5, 0.0, 3.0),
        ];
        for (op, x, y, expected) in cases {
            let v = run(vec![scalar(x), scalar(y), Op::Math { op, a: 0, b: 1, c: 1, clamp: false }], &ShadingInputs::default(), &[]);
            assert!((v.v.x - expected).abs() < 1e-5, "{op:?}({x}, {y}) = {}, not {expected}", v.v.x);
        }
        assert_eq!(wrap(1.5, 1.0, 0.5), 0.5);
        assert_eq!(wrap(-0.25, 1.0, 0.0), 0.75);
        let clamped = run(
            vec![scalar(0.7), scalar(0.6), Op::Math { op: MathOp::Add, a: 0, b: 1, c: 0, clamp: true }],
            &ShadingInputs::default(),
            &[],
        );
        assert_eq!(clamped.v.x, 1.0);
        let infinite =
            run(vec![scalar(100.0), Op::Math { op: MathOp::Exponent, a: 0, b: 0, c: 0, clamp: false }], &ShadingInputs::default(), &[]);
        assert!(infinite.v.is_finite(), "{infinite:?}");
    }

    #[test]
    fn mix_modes_match_cycles_at_known_values() {
        let (a, b) = (Vec3::new(0.2, 0.6, 0.9), Vec3::new(0.5, 0.1, 0.4));
        let t = 0.5;
        assert!((mix(Blend::Mix, t, a, b) - Vec3::new(0.35, 0.35, 0.65)).abs().max_element() < 1e-6);
        assert!((mix(Blend::Multiply, 1.0, a, b) - a * b).abs().max_element() < 1e-6);
        assert!((mix(Blend::Screen, 1.0, a, b) - (Vec3::ONE - (Vec3::ONE - a) * (Vec3::ONE - b))).abs().max_element() < 1e-6);
        assert!((mix(Blend::Add, t, a, b) - (a + 0.5 * b)).abs().max_element() < 1e-6);
        assert!(
            (mix(Blend::Overlay, 1.0, a, b) - Vec3::new(0.2 * 2.0 * 0.5, 1.0 - 2.0 * 0.9 * 0.4, 1.0 - 2.0 * 0.6 * 0.1)).abs().max_element()
                < 1e-6
        );
        for blend in [Blend::Darken, Blend::Lighten, Blend::Burn, Blend::Dodge, Blend::Divide, Blend::SoftLight, Blend::LinearLight] {
            assert!((mix(blend, 0.0, a, b) - a).abs().max_element() < 1e-6, "{blend:?} at factor 0 keeps a");
        }
    }

    #[test]
    fn ramps_hold_their_ends_and_interpolate_between_stops() {
        let ramp = |interpolation| ColorRamp { stops: vec![(0.2, Vec4::ZERO), (0.6, Vec4::ONE)], interpolation };
        let linear = ramp(RampInterpolation::Linear);
        assert_eq!(linear.at(0.0), Vec4::ZERO);
        assert_eq!(linear.at(1.0), Vec4::ONE);
        assert!((linear.at(0.3).x - 0.25).abs() < 1e-6);
        assert_eq!(ramp(RampInterpolation::Constant).at(0.59), Vec4::ZERO);
        assert!((ramp(RampInterpolation::Ease).at(0.3).x - 0.15625).abs() < 1e-6);
        assert_eq!(linear.at(f32::NAN), Vec4::ZERO);
    }

    #[test]
    fn a_udim_lookup_reads_the_tile_its_uv_falls_in() {
        let solid = |c: Vec4| Image::new(1, 1, crate::texture::Texels::Float(vec![c])).unwrap();
        let images = [solid(Vec4::X), solid(Vec4::Y), solid(Vec4::Z)];
        let tiles = vec![(1001, 0), (1002, 1), (1011, 2)];
        let at = |u: f32, v: f32| {
            let ops = vec![
                Op::Constant(Vec4::new(u, v, 0.0, 0.0)),
                Op::TiledImage { vector: 0, tiles: tiles.clone(), interpolation: Interpolation::Closest, extension: Extension::Repeat },
            ];
            run(ops, &ShadingInputs::default(), &images).v
        };
        assert_eq!(at(0.5, 0.5), Vec4::X);
        assert_eq!(at(1.5, 0.2), Vec4::Y);
        assert_eq!(at(0.3, 1.7), Vec4::Z);
        assert_eq!(at(2.5, 0.5), Vec4::ZERO); // tile 1003 is missing
        assert_eq!(at(-0.5, 0.5), Vec4::ZERO);
        assert_eq!(at(10.5, 0.5), Vec4::ZERO); // u beyond the tenth column is no tile
        let unsorted = vec![(1002, 0), (1001, 1)];
        let op = Op::TiledImage { vector: 0, tiles: unsorted, interpolation: Interpolation::Linear, extension: Extension::Repeat };
        assert!(Program::new(vec![Op::Constant(Vec4::ZERO), op]).is_err());
    }

    #[test]
    fn a_normal_map_turns_the_normal_in_its_tangent_frame_as_blender_does() {
        // Shading normal +z, tangent +x with sign +1: bitangent = n × t = +y.
        let tangents = [Vec4::new(1.0, 0.0, 0.2, 1.0)]; // not orthogonal to n: made so
        let inputs = ShadingInputs { tangents: &tangents, normal: Vec3::Z, ..Default::default() };
        let normal = |color: Vec3, strength: f32, space: NormalSpace| {
            let ops =
                vec![Op::Constant(color.extend(1.0)), Op::Constant(Vec4::splat(strength)), Op::NormalMap { color: 0, strength: 1, space }];
            run(ops, &inputs, &[]).v.truncate()
        };
        let flat = Vec3::new(0.5, 0.5, 1.0);
        assert!((normal(flat, 1.0, NormalSpace::Tangent(0)) - Vec3::Z).length() < 1e-6);
        let tilted = normal(Vec3::new(1.0, 0.5, 0.5), 1.0, NormalSpace::Tangent(0));
        assert!((tilted - Vec3::X).length() < 1e-6, "{tilted}");
        let up = normal(Vec3::new(0.5, 1.0, 0.5), 1.0, NormalSpace::Tangent(0));
        assert!((up - Vec3::Y).length() < 1e-6, "{up}");
        // A negative sign mirrors the bitangent.
        let mirrored = [Vec4::new(1.0, 0.0, 0.0, -1.0)];
        let inputs_mirrored = ShadingInputs { tangents: &mirrored, normal: Vec3::Z, ..Default::default() };
        let ops = vec![
            Op::Constant(Vec4::new(0.5, 1.0, 0.5, 1.0)),
            Op::Constant(Vec4::ONE),
            Op::NormalMap { color: 0, strength: 1, space: NormalSpace::Tangent(0) },
        ];
        assert!((run(ops, &inputs_mirrored, &[]).v.truncate() + Vec3::Y).length() < 1e-6);
        // Strength 0 keeps the interpolated normal, 0.5 goes half way (then normalised).
        assert!((normal(Vec3::new(1.0, 0.5, 0.5), 0.0, NormalSpace::Tangent(0)) - Vec3::Z).length() < 1e-6);
        let half = normal(Vec3::new(1.0, 0.5, 0.5), 0.5, NormalSpace::Tangent(0));
        assert!((half - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6, "{half}");
        // World space reads the colour as the normal; no tangent map (a zero tangent) keeps it.
        assert!((normal(Vec3::new(0.5, 1.0, 0.5), 1.0, NormalSpace::World) - Vec3::Y).length() < 1e-6);
        // Object space: the colour's normal through the object's axes (here turned 90° about
        // z, x to y): the object's +x is the world's +y.
        let axes = [Vec4::new(0.0, 1.0, 0.0, 1.0), Vec4::new(-1.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 0.0, 1.0, 1.0)];
        let inputs = ShadingInputs { colors: &axes, normal: Vec3::Z, ..Default::default() };
        let ops = vec![
            Op::Constant(Vec4::new(1.0, 0.5, 0.5, 1.0)),
            scalar(1.0),
            Op::NormalMap { color: 0, strength: 1, space: NormalSpace::Object([0, 1, 2]) },
        ];
        assert!((run(ops, &inputs, &[]).v.truncate() - Vec3::Y).length() < 1e-6);
        let zero = [Vec4::ZERO];
        let no_uv = ShadingInputs { tangents: &zero, normal: Vec3::Z, ..Default::default() };
        let ops = vec![
            Op::Constant(Vec4::new(1.0, 0.5, 0.5, 1.0)),
            Op::Constant(Vec4::ONE),
            Op::NormalMap { color: 0, strength: 1, space: NormalSpace::Tangent(0) },
        ];
        assert_eq!(run(ops, &no_uv, &[]).v.truncate(), Vec3::Z);
    }

    #[test]
    fn uv_derivatives_follow_the_triangle_and_the_mapping() {
        // A unit right triangle in the xy plane with uv = 2·(x, y).
        let uv = [Vec2::ZERO, Vec2::new(2.0, 0.0), Vec2::new(0.0, 2.0)];
        let edges = (Vec3::X, Vec3::Y);
        let v = uv_at(uv, 0.25, 0.5, edges, Vec3::new(0.01, 0.0, 0.0), Vec3::new(0.0, 0.02, 0.0));
        assert!((v.v - Vec4::new(0.5, 1.0, 0.0, 0.0)).abs().max_element() < 1e-6);
        assert!((v.dx - Vec4::new(0.02, 0.0, 0.0, 0.0)).abs().max_element() < 1e-6, "{:?}", v.dx);
        assert!((v.dy - Vec4::new(0.0, 0.04, 0.0, 0.0)).abs().max_element() < 1e-6, "{:?}", v.dy);
        // A Mapping that scales by 3 scales the footprint by 3.
        let ops = vec![Op::Uv(0), Op::Mapping { vector: 0, matrix: Mat4::from_scale(Vec3::splat(3.0)), translate: true, normalize: false }];
        let mapped = run(ops, &ShadingInputs { uv: &[v], ..Default::default() }, &[]);
        assert!((mapped.dx.x - 0.06).abs() < 1e-6 && (mapped.v.y - 3.0).abs() < 1e-6, "{mapped:?}");
        // A degenerate triangle gives no footprint, not NaN.
        let flat = uv_at(uv, 0.25, 0.5, (Vec3::X, Vec3::X), Vec3::X, Vec3::Y);
        assert_eq!((flat.dx, flat.dy), (Vec4::ZERO, Vec4::ZERO));
    }

    #[test]
    fn an_image_through_a_mapping_reads_the_mip_level_of_the_footprint() {
        // A 16×16 checker: read under a texel it is 0 or 1; over the whole image its mean.
        let texels = (0..256).map(|i| Vec4::splat(((i % 16 + i / 16) % 2) as f32)).collect();
        let images = [Image::new(16, 16, Texels::Float(texels)).unwrap()];
        let lookup = |footprint: f32| {
            let uv = Value { v: Vec4::new(0.5 / 16.0, 0.5 / 16.0, 0.0, 0.0), dx: Vec4::X * footprint, dy: Vec4::Y * footprint };
            let ops = vec![
                Op::Uv(0),
                Op::Image { vector: 0, image: 0, interpolation: Interpolation::Linear, extension: Extension::Repeat },
                Op::Channel { input: 1, channel: 0 },
            ];
            run(ops, &ShadingInputs { uv: &[uv], ..Default::default() }, &images).v.x
        };
        assert!((lookup(0.0) - 0.0).abs() < 1e-6);
        assert!((lookup(1.0) - 0.5).abs() < 1e-5);
    }

    #[test]
    fn missing_inputs_and_images_read_as_zero() {
        let v = run(
            vec![Op::Uv(3), Op::Image { vector: 0, image: 7, interpolation: Interpolation::Closest, extension: Extension::Clip }],
            &ShadingInputs::default(),
            &[],
        );
        assert_eq!(v.v, Vec4::ZERO);
    }
}
