// loam.render: the soil surface (altitude-coloured, Lambert + ambient), the rock's surface (one
// colour, lit alike), a ground grid at y = -0.5, the domain's bounding box and a sky gradient. One uniform block for all passes.
//
// Coordinates are voxel units: voxel (i, j, k) has its centre at (i, j, k), so the domain spans
// [-0.5, size - 0.5] on each axis. y is up.

struct Frame {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    // xyz: camera position.
    eye: vec4<f32>,
    // xyz: unit direction towards the light.
    light_dir: vec4<f32>,
    // xyz: grid size in voxels; w: ground extent beyond the domain, in voxels.
    grid: vec4<f32>,
    // Sand ramp: colour at the floor and at the top of the grid (linear RGB).
    sand_low: vec4<f32>,
    sand_high: vec4<f32>,
    // Sky: colour at the horizon and at the zenith (linear RGB).
    sky_horizon: vec4<f32>,
    sky_zenith: vec4<f32>,
    // The rock's colour (linear RGB), lit like the sand.
    rock: vec4<f32>,
    // x: ambient term, y: diffuse term, z: draw grid lines (0/1), w: unused.
    shading: vec4<f32>,
    // The cross-section: x its axis (0, 1, 2; negative: none), y its plane's coordinate.
    section: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

// ---- sky: one full-screen triangle at the far plane, drawn last (depth 1, LessEqual), so
// only pixels nothing else covered run its fragment shader -------------------------------------

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    // The far-plane point under this pixel, homogeneous: linear in screen space, so it is
    // interpolated here and divided per pixel instead of multiplying a matrix per pixel.
    @location(0) far: vec4<f32>,
}

@vertex
fn sky_vs(@builtin(vertex_index) i: u32) -> SkyOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let ndc = uv * 2.0 - 1.0;
    var out: SkyOut;
    out.clip = vec4<f32>(ndc, 1.0, 1.0);
    out.far = frame.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    return out;
}

@fragment
fn sky_fs(in: SkyOut) -> @location(0) vec4<f32> {
    let dir = normalize(in.far.xyz / in.far.w - frame.eye.xyz);
    let t = clamp((dir.y + 0.02) * 2.5, 0.0, 1.0);
    let c = mix(frame.sky_horizon.rgb, frame.sky_zenith.rgb, sqrt(t));
    return vec4<f32>(c, 1.0);
}

// ---- ground: a plane at y = -0.5 with a voxel grid, darker under the domain --------------------

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn ground_vs(@builtin(vertex_index) i: u32) -> GroundOut {
    // Two triangles covering the domain's footprint widened by grid.w on each side.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(1.0, 0.0),
    );
    let c = corners[i];
    let lo = vec2<f32>(-0.5) - frame.grid.w;
    let hi = frame.grid.xz - 0.5 + frame.grid.w;
    let xz = mix(lo, hi, c);
    let world = vec3<f32>(xz.x, -0.5, xz.y);
    var out: GroundOut;
    out.clip = frame.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    return out;
}

fn grid_line(coord: vec2<f32>, spacing: f32) -> f32 {
    let p = coord / spacing;
    let w = fwidth(p);
    let d = abs(fract(p - 0.5) - 0.5) / max(w, vec2<f32>(1e-4));
    return 1.0 - clamp(min(d.x, d.y), 0.0, 1.0);
}

@fragment
fn ground_fs(in: GroundOut) -> @location(0) vec4<f32> {
    let xz = in.world.xz + 0.5; // voxel faces at integers
    let inside = all(xz >= vec2<f32>(0.0)) && all(xz <= frame.grid.xz);
    var base = vec3<f32>(0.16, 0.17, 0.19);
    if inside {
        base = vec3<f32>(0.10, 0.10, 0.11);
    }
    let lines = frame.shading.z * max(grid_line(xz, 8.0) * 0.6, grid_line(xz, 1.0) * 0.07);
    var c = mix(base, vec3<f32>(0.42, 0.44, 0.48), lines);
    // Fade into the horizon colour far from the domain.
    let centre = frame.grid.xz * 0.5;
    let r = length(xz - centre) / (length(frame.grid.xz) * 0.5 + frame.grid.w);
    c = mix(c, frame.sky_horizon.rgb * 0.6, clamp((r - 0.6) * 2.5, 0.0, 1.0));
    return vec4<f32>(c, 1.0);
}

// ---- bounding box: 12 edges as a line list ------------------------------------------------------

@vertex
fn box_vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // Edge e joins corners a and b; a corner's bits are (x, y, z).
    var ends = array<u32, 24>(
        0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, // along x
        0u, 2u, 1u, 3u, 4u, 6u, 5u, 7u, // along y
        0u, 4u, 1u, 5u, 2u, 6u, 3u, 7u, // along z
    );
    let c = ends[i];
    let bits = vec3<f32>(f32(c & 1u), f32((c >> 1u) & 1u), f32((c >> 2u) & 1u));
    let p = mix(vec3<f32>(-0.5), frame.grid.xyz - 0.5, bits);
    return frame.view_proj * vec4<f32>(p, 1.0);
}

@fragment
fn box_fs() -> @location(0) vec4<f32> {
    return vec4<f32>(0.55, 0.58, 0.64, 1.0);
}

// ---- soil surface: the extracted mesh ----------------------------------------------------------

struct SurfaceIn {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
}

struct SurfaceOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

@vertex
fn surface_vs(in: SurfaceIn) -> SurfaceOut {
    var out: SurfaceOut;
    out.clip = frame.view_proj * vec4<f32>(in.position.xyz, 1.0);
    out.world = in.position.xyz;
    out.normal = in.normal.xyz;
    return out;
}

/// The seed's altitude colouring: dark ochre at the floor, pale sand at the top of the grid.
fn sand_colour(y: f32) -> vec3<f32> {
    let t = clamp((y + 0.5) / max(frame.grid.y, 1.0), 0.0, 1.0);
    return mix(frame.sand_low.rgb, frame.sand_high.rgb, t);
}

/// Lambert + hemisphere ambient for a surface normal (flipped towards the viewer on back faces).
fn light(normal: vec3<f32>, front: bool) -> f32 {
    var n = normal;
    let len = length(n);
    if len > 1e-6 {
        n = n / len;
    } else {
        n = vec3<f32>(0.0, 1.0, 0.0);
    }
    if !front {
        n = -n;
    }
    let lambert = max(dot(n, frame.light_dir.xyz), 0.0);
    // Hemisphere ambient: a little brighter facing the sky than facing the ground.
    let ambient = frame.shading.x * (0.75 + 0.25 * n.y);
    return ambient + frame.shading.y * lambert;
}

/// Whether a point lies beyond the cross-section's plane (cut away).
fn cut_away(world: vec3<f32>) -> bool {
    let axis = i32(frame.section.x);
    return axis >= 0 && world[axis] > frame.section.y;
}

@fragment
fn surface_fs(in: SurfaceOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if cut_away(in.world) {
        discard;
    }
    return vec4<f32>(sand_colour(in.world.y) * light(in.normal, front), 1.0);
}

// ---- the sand's surface coloured by speed: the voxel its position rounds to, from the volume the
// host fills (0 at rest to 1 at the top of the ramp), on the cross-section's ramp ---------------

@group(1) @binding(0) var speed_volume: texture_3d<f32>;

/// Dark blue at rest, through teal and yellow, to white at the top (linear RGB).
fn speed_colour(t: f32) -> vec3<f32> {
    var stops = array<vec3<f32>, 5>(
        vec3<f32>(0.012, 0.021, 0.156), vec3<f32>(0.012, 0.262, 0.305), vec3<f32>(0.188, 0.578, 0.102),
        vec3<f32>(0.955, 0.716, 0.045), vec3<f32>(1.0, 0.955, 0.831),
    );
    let x = clamp(t, 0.0, 1.0) * 4.0;
    let i = min(u32(floor(x)), 3u);
    return mix(stops[i], stops[i + 1u], x - f32(i));
}

@fragment
fn surface_speed_fs(in: SurfaceOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if cut_away(in.world) {
        discard;
    }
    let size = vec3<i32>(textureDimensions(speed_volume));
    let v = clamp(vec3<i32>(round(in.world)), vec3<i32>(0), size - 1);
    let t = textureLoad(speed_volume, v, 0).r;
    return vec4<f32>(speed_colour(t) * light(in.normal, front), 1.0);
}

// ---- rock: its surface, meshed once on the host, drawn with surface_vs in the rock's colour -----

@fragment
fn rock_fs(in: SurfaceOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if cut_away(in.world) {
        discard;
    }
    return vec4<f32>(frame.rock.rgb * light(in.normal, front), 1.0);
}

// ---- cross-section: the plane across frame.section's axis, showing the image the host made of
// that layer of voxels (one texel a voxel; see-through where its alpha is below half) ----------

@group(1) @binding(0) var section_image: texture_2d<f32>;

struct SectionOut {
    @builtin(position) clip: vec4<f32>,
    // The image's columns and rows, in voxels.
    @location(0) texel: vec2<f32>,
}

@vertex
fn section_vs(@builtin(vertex_index) i: u32) -> SectionOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let axis = u32(max(frame.section.x, 0.0));
    // Columns and rows along (z, y) across x, (x, z) across y, (x, y) across z: Section::image_axes.
    var u = 0u;
    var v = 1u;
    if axis == 0u {
        u = 2u;
    } else if axis == 1u {
        v = 2u;
    }
    let uv = corners[i];
    var p = vec3<f32>(0.0);
    p[axis] = frame.section.y;
    p[u] = mix(-0.5, frame.grid[u] - 0.5, uv.x);
    p[v] = mix(-0.5, frame.grid[v] - 0.5, uv.y);
    var out: SectionOut;
    out.clip = frame.view_proj * vec4<f32>(p, 1.0);
    out.texel = uv * vec2<f32>(frame.grid[u], frame.grid[v]);
    return out;
}

@fragment
fn section_fs(in: SectionOut) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(section_image));
    let t = clamp(vec2<i32>(floor(in.texel)), vec2<i32>(0), size - 1);
    let c = textureLoad(section_image, t, 0);
    if c.a < 0.5 {
        discard;
    }
    return vec4<f32>(c.rgb, 1.0);
}
