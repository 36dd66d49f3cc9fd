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
// interpolation makes the sample transparent. The opacity correction uses the path length between
// two planes along this pixel's ray: step / cos(angle between the ray and the view direction).
inline constexpr const char* kVolumeFragment = R"(#version 330 core
in vec3 tc;
in vec3 local;
uniform sampler3D volume;
uniform sampler1D lut;
uniform vec3 eye;
uniform vec3 forward;
uniform float step_over_reference;
out vec4 colour;
void main() {
    float t = texture(volume, tc).r;
    if (isnan(t)) discard;
    vec4 c = texture(lut, t);
    if (!(c.a > 0.0)) discard;  // adds nothing under "over"
    float path = step_over_reference / dot(normalize(local - eye), forward);
    float a = c.a >= 1.0 ? 1.0 : 1.0 - exp2(log2(1.0 - c.a) * path);
    colour = vec4(c.rgb, a);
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
