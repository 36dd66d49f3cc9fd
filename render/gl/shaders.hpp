// GLSL 3.30 core sources of the slicing renderer.
#pragma once

namespace pf::render::gl::shaders {

// Slices: positions in the local frame; the texture coordinate is an affine map of the position
// (texture axes s, t, r = field axes z, y, x, since the field is stored with z fastest).
inline constexpr const char* kVolumeVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 mvp;
uniform vec3 tc_scale;
uniform vec3 tc_offset;
out vec3 tc;
out vec3 local;
void main() {
    local = position;
    tc = position.zyx * tc_scale + tc_offset;
    gl_Position = mvp * vec4(position, 1.0);
}
)";

// Pre-classified volume: the texture holds t = normalized(value); a NaN anywhere in the
// interpolation makes the sample transparent. The path length between two planes along this
// pixel's ray is step / cos(angle between the ray and the view direction). Slab classification as
// render/scene.hpp says: mode 0 preintegrated (the slab to the next plane through the 2D table:
// rgb = mean colour, a = mean extinction per reference length), 1 point, 2 jittered (the sample
// moved along the ray by (jitter - 0.5) of the path; the same noise as pixel_jitter()).
inline constexpr const char* kVolumeFragment = R"(#version 330 core
in vec3 tc;
in vec3 local;
uniform sampler3D volume;
uniform sampler1D lut;
uniform sampler2D slabs;
uniform int mode;
uniform float slab_entries;
uniform float image_height;
uniform vec3 eye;
uniform vec3 forward;
uniform float step_over_reference;
uniform float step_local;
uniform vec3 tc_scale;
uniform int shading;
out vec4 colour;
// The headlight factor of render/scene.hpp's shading at texture point p (1 where t is flat).
float shade(vec3 p, vec3 dir) {
    if (shading == 0) return 1.0;
    vec3 texel = 1.0 / vec3(textureSize(volume, 0));
    vec3 g = 0.5 * vec3(texture(volume, p + vec3(texel.x, 0.0, 0.0)).r - texture(volume, p - vec3(texel.x, 0.0, 0.0)).r,
                        texture(volume, p + vec3(0.0, texel.y, 0.0)).r - texture(volume, p - vec3(0.0, texel.y, 0.0)).r,
                        texture(volume, p + vec3(0.0, 0.0, texel.z)).r - texture(volume, p - vec3(0.0, 0.0, texel.z)).r);
    if (abs(g.x) + abs(g.y) + abs(g.z) < 1e-4) return 1.0;
    vec3 n = normalize((g * tc_scale / texel).zyx);  // d t / d local, in local (x, y, z) order
    return 0.35 + 0.65 * abs(dot(n, dir));
}
void main() {
    vec3 dir = normalize(local - eye);
    float cos_theta = dot(dir, forward);
    float path = step_over_reference / cos_theta;
    vec3 ray_tc = dir.zyx * tc_scale * (step_local / cos_theta);  // one plane further, in texture space
    if (mode == 0) {
        float front = texture(volume, tc).r;
        float back = texture(volume, tc + ray_tc).r;
        if (isnan(front) || isnan(back)) discard;
        vec2 at = (vec2(back, front) * (slab_entries - 1.0) + 0.5) / slab_entries;
        vec4 c = texture(slabs, at);
        if (!(c.a > 0.0)) discard;
        colour = vec4(c.rgb * shade(tc, dir), 1.0 - exp(-path * c.a));
        return;
    }
    vec3 p = tc;
    if (mode == 2) {
        vec2 px = vec2(floor(gl_FragCoord.x), image_height - 1.0 - floor(gl_FragCoord.y));
        float f = fract(0.06711056 * px.x + 0.00583715 * px.y);
        p += (fract(52.9829189 * f) - 0.5) * ray_tc;
    }
    float t = texture(volume, p).r;
    if (isnan(t)) discard;
    vec4 c = texture(lut, t);
    if (!(c.a > 0.0)) discard;  // adds nothing under "over"
    float a = c.a >= 1.0 ? 1.0 : 1.0 - exp2(log2(1.0 - c.a) * path);
    colour = vec4(c.rgb * shade(p, dir), a);
}
)";

inline constexpr const char* kSurfaceVertex = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in float scalar;
uniform mat4 mvp;
out vec3 v_local;
out vec3 v_normal;
out float v_scalar;
void main() {
    v_local = position;
    v_normal = normal;
    v_scalar = scalar;
    gl_Position = mvp * vec4(position, 1.0);
}
)";

// Meshes (lit by a headlight, two-sided: |n.l|; flat normals from derivatives when the mesh has
// none) and lines (unlit). Colour: constant, or the normalised vertex scalar through the LUT (a NaN
// scalar falls back to the constant colour); alpha always from the constant colour.
inline constexpr const char* kSurfaceFragment = R"(#version 330 core
in vec3 v_local;
in vec3 v_normal;
in float v_scalar;
uniform vec4 base_colour;
uniform int use_lut;
uniform int lit;
uniform int has_normals;
uniform vec3 eye;
uniform sampler1D lut;
out vec4 colour;
void main() {
    vec3 rgb = base_colour.rgb;
    if (use_lut == 1 && !isnan(v_scalar)) rgb = texture(lut, v_scalar).rgb;
    if (lit == 1) {
        vec3 n = has_normals == 1 ? v_normal : cross(dFdx(v_local), dFdy(v_local));
        float len = length(n);
        float diffuse = len > 0.0 ? abs(dot(n / len, normalize(eye - v_local))) : 1.0;
        rgb *= 0.3 + 0.7 * diffuse;
    }
    colour = vec4(rgb, base_colour.a);
}
)";

}  // namespace pf::render::gl::shaders
