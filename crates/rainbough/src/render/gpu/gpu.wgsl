// The GPU preview: the same look as the software preview renderer
// (render/preview.rs), drawn by wgpu. Flat, two-sided lighting from the
// scene's first light; water blended over what is behind it; a ground
// with the scene's shadow.

struct Globals {
    eye: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    forward: vec4<f32>,
    // tan of half the horizontal and vertical fields of view, near plane,
    // ground height.
    lens: vec4<f32>,
    // towards the light
    light: vec4<f32>,
    // scene centre, and size in w
    centre: vec4<f32>,
    // width, height in pixels
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(1) @binding(0) var tex: texture_2d<f32>;
@group(1) @binding(1) var samp: sampler;

struct VIn {
    @location(0) pos: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) colour: vec4<f32>,
};

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) colour: vec4<f32>,
};

// Depth 1 - near / z in [0, 1) beyond the near plane.
fn project(p: vec3<f32>) -> vec4<f32> {
    let d = p - g.eye.xyz;
    let z = dot(d, g.forward.xyz);
    return vec4<f32>(dot(d, g.right.xyz) / g.lens.x, dot(d, g.up.xyz) / g.lens.y, z - g.lens.z, z);
}

@vertex
fn vs_main(v: VIn) -> VOut {
    var o: VOut;
    o.clip = project(v.pos);
    o.world = v.pos;
    o.uv = v.uv;
    o.colour = v.colour;
    return o;
}

struct Light {
    lit: f32,
    spec: f32,
    fresnel: f32,
};

fn shade(world: vec3<f32>) -> Light {
    let face = normalize(cross(dpdx(world), dpdy(world)));
    let view = normalize(g.eye.xyz - world);
    var n = face;
    if (dot(n, view) < 0.0) {
        n = -n;
    }
    let l = g.light.xyz;
    var s: Light;
    s.lit = 0.35 + 0.65 * max(dot(n, l), 0.0);
    let half_way = normalize(l + view);
    s.spec = pow(max(dot(n, half_way), 0.0), 60.0);
    s.fresnel = 0.08 + 0.92 * pow(1.0 - abs(dot(n, view)), 5.0);
    return s;
}

@fragment
fn fs_solid(v: VOut) -> @location(0) vec4<f32> {
    let s = shade(v.world);
    return vec4<f32>(v.colour.rgb * s.lit, 1.0);
}

@fragment
fn fs_leaf(v: VOut) -> @location(0) vec4<f32> {
    let s = shade(v.world);
    let t = textureSample(tex, samp, v.uv);
    if (t.a < 0.5) {
        discard;
    }
    return vec4<f32>(t.rgb * s.lit + vec3<f32>(0.25 * s.spec), 1.0);
}

// Premultiplied: blended as src + (1 - alpha) dst, that is
// 0.9 (1 - a) under + a sky + 0.9 spec.
@fragment
fn fs_water(v: VOut) -> @location(0) vec4<f32> {
    let s = shade(v.world);
    let a = 0.35 + 0.5 * s.fresnel;
    let sky = vec3<f32>(0.78, 0.84, 0.92);
    return vec4<f32>(a * sky + vec3<f32>(0.9 * s.spec), 1.0 - 0.9 * (1.0 - a));
}

// A tapered streak: (1 - a) dst + a * 0.92 with a = 0.4 at the drop (the
// head, vertex alpha 1) falling to 0 at the tail.
@fragment
fn fs_streak(v: VOut) -> @location(0) vec4<f32> {
    let a = 0.4 * v.colour.a;
    return vec4<f32>(vec3<f32>(a * 0.92), a);
}

// A selected leaf (the viewer's), drawn again over itself: a premultiplied
// warm glow, 0.45 over the leaf, inside its outline, seen through what
// is in front of it.
@fragment
fn fs_highlight(v: VOut) -> @location(0) vec4<f32> {
    let s = shade(v.world);
    if (textureSample(tex, samp, v.uv).a < 0.5) {
        discard;
    }
    return vec4<f32>(0.45 * vec3<f32>(1.0, 0.8, 0.25) * (0.5 + 0.5 * s.lit), 0.45);
}

// The shadow mask: the solid triangles pressed onto the ground.
@fragment
fn fs_shadow(v: VOut) -> @location(0) vec4<f32> {
    let t = textureSample(tex, samp, v.uv);
    if (t.a < 0.5) {
        discard;
    }
    return vec4<f32>(1.0, 1.0, 1.0, 1.0);
}

struct BgOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> BgOut {
    var p = array<vec2<f32>, 3>(vec2<f32>(-1.0, -1.0), vec2<f32>(3.0, -1.0), vec2<f32>(-1.0, 3.0));
    var o: BgOut;
    o.clip = vec4<f32>(p[i], 0.0, 1.0);
    return o;
}

struct BgFrag {
    @location(0) colour: vec4<f32>,
    @builtin(frag_depth) depth: f32,
};

// Sky, or the ground (darkened under the shadow mask in `tex`).
@fragment
fn fs_background(v: BgOut) -> BgFrag {
    let x = (v.clip.x / g.viewport.x * 2.0 - 1.0) * g.lens.x;
    let y = (1.0 - v.clip.y / g.viewport.y * 2.0) * g.lens.y;
    let d = normalize(g.forward.xyz + g.right.xyz * x + g.up.xyz * y);
    var o: BgFrag;
    let s = 0.5 + 0.5 * d.z;
    o.colour = vec4<f32>(0.55 - 0.3 * s, 0.6 - 0.28 * s, 0.66 - 0.24 * s, 1.0);
    o.depth = 1.0;
    if (d.z < -1e-6) {
        let dist = (g.lens.w - g.eye.z) / d.z;
        let p = g.eye.xyz + d * dist;
        let fade = exp(-length(p.xy - g.centre.xy) / (8.0 * g.centre.w));
        let grey = 0.42 * fade + 0.3 * (1.0 - fade);
        var c = vec3<f32>(grey, grey * 0.92, grey * 0.78);
        let mask = textureLoad(tex, vec2<i32>(v.clip.xy), 0).r;
        if (mask > 0.5) {
            c = c * 0.55;
        }
        o.colour = vec4<f32>(c, 1.0);
        let z = dist * dot(d, g.forward.xyz);
        o.depth = clamp(1.0 - g.lens.z / z, 0.0, 1.0);
    }
    return o;
}
