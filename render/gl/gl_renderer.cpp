// The OpenGL slicing renderer: classification and upload of the 3D texture, slices, surfaces,
// readback. See gl_renderer.hpp for the draw order and the threading rules.
#include "render/gl/gl_renderer.hpp"

#include <glad/gl.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdlib>
#include <future>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "render/gl/classify.hpp"
#include "render/gl/empty_space.hpp"
#include "render/gl/gl_context.hpp"
#include "render/gl/render_thread.hpp"
#include "render/gl/shaders.hpp"
#include "render/gl/slice_geometry.hpp"
#include "core/settings.hpp"

namespace pf::render {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

const char* precision_label(TexturePrecision p) {
    switch (p) {
    case TexturePrecision::U8: return "u8";
    case TexturePrecision::F16: return "f16";
    case TexturePrecision::F32: return "f32";
    }
    return "?";
}

std::size_t texel_bytes(TexturePrecision p) {
    return p == TexturePrecision::U8 ? 1 : p == TexturePrecision::F16 ? 2 : 4;
}

void check_gl(const GladGLContext& gl, const char* what) {
    const GLenum e = gl.GetError();
    if (e == GL_NO_ERROR) return;
    std::ostringstream s;
    s << "OpenGL error 0x" << std::hex << e << " (" << (e == GL_OUT_OF_MEMORY ? "out of memory" : "invalid call")
      << ") in " << what;
    throw std::runtime_error(s.str());
}

GLuint compile(const GladGLContext& gl, GLenum kind, const char* source) {
    const GLuint s = gl.CreateShader(kind);
    gl.ShaderSource(s, 1, &source, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
        gl.DeleteShader(s);
        throw std::runtime_error(std::string("OpenGL: shader does not compile: ") + log);
    }
    return s;
}

GLuint link_program(const GladGLContext& gl, const char* vertex, const char* fragment) {
    const GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex);
    const GLuint fs = compile(gl, GL_FRAGMENT_SHADER, fragment);
    const GLuint p = gl.CreateProgram();
    gl.AttachShader(p, vs);
    gl.AttachShader(p, fs);
    gl.LinkProgram(p);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
        gl.DeleteProgram(p);
        throw std::runtime_error(std::string("OpenGL: program does not link: ") + log);
    }
    return p;
}

void validate(const VolumeScene& scene) {
    if (scene.width == 0 || scene.height == 0) throw std::invalid_argument("image width and height must be >= 1 px");
    if (scene.slices < 1) throw std::invalid_argument("slices must be >= 1");
    if (scene.field) {
        if (scene.transfer.lut.empty()) throw std::invalid_argument("the transfer function's lookup table is empty");
        if (!(scene.transfer.opacity_reference_length_m > 0.0))
            throw std::invalid_argument("opacity_reference_length_m must be > 0 m");
    }
    for (const MeshLayer& m : scene.meshes)
        if (!m.scalar.empty() && m.mesh && !m.mesh->vertex_scalars.count(m.scalar))
            throw std::invalid_argument("mesh has no vertex scalar '" + m.scalar + "'");
    for (const LineLayer& l : scene.lines)
        if (!l.scalar.empty() && l.lines && !l.lines->vertex_scalars.count(l.scalar))
            throw std::invalid_argument("polylines have no vertex scalar '" + l.scalar + "'");
}

bool has_nan(const ScalarField3D& field) {
    return field.visit([](const auto& v) {
        return tbb::parallel_reduce(
            tbb::blocked_range<std::size_t>(0, v.size(), 1 << 16), false,
            [&](const tbb::blocked_range<std::size_t>& r, bool found) {
                for (std::size_t i = r.begin(); i != r.end() && !found; ++i) found = std::isnan(v[i]);
                return found;
            },
            [](bool a, bool b) { return a || b; });
    });
}

// Texture sample count per field axis within the size and byte limits (the box stays the same).
Dims3 texture_dims(const Dims3& dims, std::size_t bytes_per_texel, GLint max_side) {
    const double voxels = static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * static_cast<double>(dims[2]);
    double factor = std::cbrt(std::max(1.0, voxels * static_cast<double>(bytes_per_texel) / kMaxVolumeTextureBytes));
    for (std::size_t a = 0; a < 3; ++a)
        factor = std::max(factor, static_cast<double>(dims[a]) / static_cast<double>(max_side));
    if (factor <= 1.0) return dims;
    for (;;) {
        Dims3 out{};
        double bytes = static_cast<double>(bytes_per_texel);
        bool fits = true;
        for (std::size_t a = 0; a < 3; ++a) {
            out[a] = dims[a] <= 2 ? dims[a]
                                  : std::max<std::size_t>(2, static_cast<std::size_t>(static_cast<double>(dims[a]) / factor));
            bytes *= static_cast<double>(out[a]);
            fits = fits && out[a] <= static_cast<std::size_t>(max_side);
        }
        if (fits && bytes <= kMaxVolumeTextureBytes) return out;
        factor *= 1.02;
    }
}

// A 3D texture kept on the render thread for a field: keyed by the field's identity (its address
// while the weak pointer says the same object is alive) and the value mapping it was classified
// with, so another camera or another colour/opacity table over the same range draws at once.
struct KeptTexture {
    GLuint name = 0;
    const ScalarField3D* field = nullptr;
    std::weak_ptr<const ScalarField3D> field_alive;
    double lo = 0.0, hi = 0.0, threshold = 0.0;
    Scale scale = Scale::Linear;
    TexturePrecision requested = TexturePrecision::F32, uploaded = TexturePrecision::F32;
    Dims3 dims{0, 0, 0};
    std::size_t bytes = 0;
    std::vector<std::string> warnings;
    // The value range of each brick of the field (empty-space skipping); null when the texture is
    // resampled (its texels then mix samples of neighbouring bricks).
    std::shared_ptr<const gl::BrickRanges> bricks;
    std::uint64_t last_use = 0;
    int pins = 0;           // renders in flight that use it: never evicted while > 0
    bool complete = false;  // every slab uploaded
};

bool same_mapping(const KeptTexture& t, const VolumeScene& scene) {
    const TransferFunction& tf = scene.transfer;
    return t.complete && t.field == scene.field.get() && t.field_alive.lock() == scene.field && t.lo == tf.lo &&
           t.hi == tf.hi && t.scale == tf.scale && t.threshold == tf.linear_threshold && t.requested == scene.precision;
}

// The renderer's GL objects, kept for the render thread's life (render_thread.hpp). Used only by
// jobs, i.e. only on the render thread.
struct SlicingState final : gl::RenderThread::Resources {
    const GladGLContext& gl;
    GLuint volume_program = 0, surface_program = 0;
    GLuint vao = 0, vbo_position = 0, vbo_normal = 0, vbo_scalar = 0, ebo = 0;
    GLuint fbo = 0, colour_rb = 0, depth_rb = 0;
    std::size_t fbo_width = 0, fbo_height = 0;
    GLuint lut_texture = 0, slab_texture = 0;
    GLint max_3d_size = 0, max_rb_size = 0;
    float line_width_max = 1.0f;
    std::vector<std::unique_ptr<KeptTexture>> textures;
    std::uint64_t clock = 0;

    explicit SlicingState(const GladGLContext& g);
    ~SlicingState() override;
    static SlicingState& of(gl::Context& c, std::unique_ptr<gl::RenderThread::Resources>& slot);

    KeptTexture* find(const VolumeScene& scene);
    void release(KeptTexture* t);  // unpins; drops it when it never completed
    void evict(std::size_t budget, const KeptTexture* keep);
    void ensure_framebuffer(std::size_t w, std::size_t h);
    void upload_lut(const TransferFunction& tf);
    void upload_slabs(const PreintegratedTable& table);
    void draw_surfaces(const VolumeScene& scene, const gl::LocalFrame& frame, const Mat4& mvp);
    void draw_volume(const VolumeScene& scene, const KeptTexture& texture, const gl::LocalFrame& frame, const Mat4& mvp,
                     const SliceStack& stack, const std::vector<std::array<float, 3>>& triangles);
    std::vector<float> read_pixels(std::size_t w, std::size_t h);
};

SlicingState::SlicingState(const GladGLContext& g) : gl(g) {
    volume_program = link_program(g, gl::shaders::kVolumeVertex, gl::shaders::kVolumeFragment);
    surface_program = link_program(g, gl::shaders::kSurfaceVertex, gl::shaders::kSurfaceFragment);
    g.GenVertexArrays(1, &vao);
    g.GenBuffers(1, &vbo_position);
    g.GenBuffers(1, &vbo_normal);
    g.GenBuffers(1, &vbo_scalar);
    g.GenBuffers(1, &ebo);
    g.GenTextures(1, &lut_texture);
    g.GenTextures(1, &slab_texture);
    g.GetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &max_3d_size);
    g.GetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb_size);
    float range[2] = {1.0f, 1.0f};
    g.GetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
    line_width_max = std::max(1.0f, range[1]);
    check_gl(g, "renderer set-up");
}

SlicingState::~SlicingState() {
    const auto& g = gl;
    for (const auto& t : textures) g.DeleteTextures(1, &t->name);
    g.DeleteProgram(volume_program);
    g.DeleteProgram(surface_program);
    g.DeleteVertexArrays(1, &vao);
    const GLuint buffers[] = {vbo_position, vbo_normal, vbo_scalar, ebo};
    g.DeleteBuffers(4, buffers);
    g.DeleteTextures(1, &lut_texture);
    g.DeleteTextures(1, &slab_texture);
    if (fbo) g.DeleteFramebuffers(1, &fbo);
    const GLuint rbs[] = {colour_rb, depth_rb};
    if (colour_rb) g.DeleteRenderbuffers(2, rbs);
}

SlicingState& SlicingState::of(gl::Context& c, std::unique_ptr<gl::RenderThread::Resources>& slot) {
    if (!slot) slot = std::make_unique<SlicingState>(c.gl());
    return static_cast<SlicingState&>(*slot);
}

KeptTexture* SlicingState::find(const VolumeScene& scene) {
    KeptTexture* best = nullptr;
    for (const auto& t : textures)
        if (same_mapping(*t, scene) && (!best || t->last_use > best->last_use)) best = t.get();
    if (best) {
        best->last_use = ++clock;
        ++best->pins;
    }
    return best;
}

void SlicingState::release(KeptTexture* t) {
    --t->pins;
    if (t->complete || t->pins > 0) return;
    gl.DeleteTextures(1, &t->name);
    std::erase_if(textures, [t](const auto& p) { return p.get() == t; });
}

// Drops the textures of fields that are gone, then the least recently used ones until the rest
// fit the budget; never one in use, nor `keep`.
void SlicingState::evict(std::size_t budget, const KeptTexture* keep) {
    auto drop = [&](std::size_t i) {
        gl.DeleteTextures(1, &textures[i]->name);
        textures.erase(textures.begin() + static_cast<std::ptrdiff_t>(i));
    };
    for (std::size_t i = textures.size(); i-- > 0;)
        if (textures[i]->complete && textures[i]->pins == 0 && textures[i].get() != keep &&
            textures[i]->field_alive.expired())
            drop(i);
    for (;;) {
        std::size_t total = 0, oldest = textures.size();
        for (std::size_t i = 0; i < textures.size(); ++i) {
            total += textures[i]->bytes;
            const KeptTexture& t = *textures[i];
            if (t.complete && t.pins == 0 && &t != keep &&
                (oldest == textures.size() || t.last_use < textures[oldest]->last_use))
                oldest = i;
        }
        if (total <= budget || oldest == textures.size()) return;
        drop(oldest);
    }
}

void SlicingState::ensure_framebuffer(std::size_t w, std::size_t h) {
    const auto& g = gl;
    if (w > static_cast<std::size_t>(max_rb_size) || h > static_cast<std::size_t>(max_rb_size))
        throw std::invalid_argument("image size " + std::to_string(w) + " x " + std::to_string(h) +
                                    " px exceeds this GL's limit of " + std::to_string(max_rb_size) + " px per side");
    if (fbo && w == fbo_width && h == fbo_height) {
        g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
        return;
    }
    if (!fbo) {
        g.GenFramebuffers(1, &fbo);
        g.GenRenderbuffers(1, &colour_rb);
        g.GenRenderbuffers(1, &depth_rb);
    }
    const auto gw = static_cast<GLsizei>(w), gh = static_cast<GLsizei>(h);
    g.BindRenderbuffer(GL_RENDERBUFFER, colour_rb);
    g.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, gw, gh);
    g.BindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    g.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, gw, gh);
    g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour_rb);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    check_gl(g, "framebuffer allocation");
    if (g.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw std::runtime_error("OpenGL: the RGBA32F + depth framebuffer is incomplete on this driver");
    fbo_width = w;
    fbo_height = h;
}

void SlicingState::upload_lut(const TransferFunction& tf) {
    const auto& g = gl;
    g.BindTexture(GL_TEXTURE_1D, lut_texture);
    g.TexImage1D(GL_TEXTURE_1D, 0, GL_RGBA32F, static_cast<GLsizei>(tf.lut.size()), 0, GL_RGBA, GL_FLOAT,
                 tf.lut.data());
    g.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    g.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    g.TexParameteri(GL_TEXTURE_1D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
}

void SlicingState::upload_slabs(const PreintegratedTable& table) {
    const auto& g = gl;
    g.BindTexture(GL_TEXTURE_2D, slab_texture);
    // Width = back value, height = front value (row f of the table is texture row f).
    g.TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, static_cast<GLsizei>(table.n), static_cast<GLsizei>(table.n), 0, GL_RGBA,
                 GL_FLOAT, table.entries.data());
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
}

void SlicingState::draw_surfaces(const VolumeScene& scene, const gl::LocalFrame& frame, const Mat4& mvp) {
    const auto& g = gl;
    g.UseProgram(surface_program);
    g.UniformMatrix4fv(g.GetUniformLocation(surface_program, "mvp"), 1, GL_FALSE, mvp.data());
    const auto eye = frame.to_local(scene.camera.eye);
    g.Uniform3f(g.GetUniformLocation(surface_program, "eye"), eye[0], eye[1], eye[2]);
    g.Uniform1i(g.GetUniformLocation(surface_program, "lut"), 1);
    g.ActiveTexture(GL_TEXTURE1);
    g.BindVertexArray(vao);
    g.Enable(GL_DEPTH_TEST);
    g.DepthFunc(GL_LESS);
    g.DepthMask(GL_TRUE);

    auto upload = [&](const std::vector<std::array<float, 3>>& vertices, const std::vector<std::array<float, 3>>* normals,
                      const std::vector<float>* scalars, const TransferFunction& cmap, const Rgba& colour, bool lit) {
        std::vector<std::array<float, 3>> local(vertices.size());
        for (std::size_t i = 0; i < vertices.size(); ++i) local[i] = frame.to_local(vertices[i]);
        g.BindBuffer(GL_ARRAY_BUFFER, vbo_position);
        g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(local.size() * 12), local.data(), GL_STREAM_DRAW);
        g.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
        g.EnableVertexAttribArray(0);
        const bool has_normals = normals && normals->size() == vertices.size();
        if (has_normals) {
            g.BindBuffer(GL_ARRAY_BUFFER, vbo_normal);
            g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(normals->size() * 12), normals->data(), GL_STREAM_DRAW);
            g.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
            g.EnableVertexAttribArray(1);
        } else {
            g.DisableVertexAttribArray(1);
            g.VertexAttrib3f(1, 0.0f, 0.0f, 0.0f);
        }
        const bool use_lut = scalars && scalars->size() == vertices.size() && !cmap.lut.empty();
        if (use_lut) {
            std::vector<float> t(scalars->size());
            for (std::size_t i = 0; i < t.size(); ++i) t[i] = cmap.normalized((*scalars)[i]);
            g.BindBuffer(GL_ARRAY_BUFFER, vbo_scalar);
            g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(t.size() * 4), t.data(), GL_STREAM_DRAW);
            g.VertexAttribPointer(2, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
            g.EnableVertexAttribArray(2);
            upload_lut(cmap);
        } else {
            g.DisableVertexAttribArray(2);
            g.VertexAttrib1f(2, 0.0f);
        }
        g.Uniform4f(g.GetUniformLocation(surface_program, "base_colour"), colour[0], colour[1], colour[2], colour[3]);
        g.Uniform1i(g.GetUniformLocation(surface_program, "use_lut"), use_lut ? 1 : 0);
        g.Uniform1i(g.GetUniformLocation(surface_program, "lit"), lit ? 1 : 0);
        g.Uniform1i(g.GetUniformLocation(surface_program, "has_normals"), has_normals ? 1 : 0);
        if (colour[3] < 1.0f) g.Enable(GL_BLEND);
        else g.Disable(GL_BLEND);
    };

    for (const MeshLayer& layer : scene.meshes) {
        if (!layer.mesh || layer.mesh->triangles.empty()) continue;
        const TriangleMesh& m = *layer.mesh;
        const std::vector<float>* scalars = layer.scalar.empty() ? nullptr : &m.vertex_scalars.at(layer.scalar);
        for (const auto& tri : m.triangles)
            for (std::uint32_t v : tri)
                if (v >= m.vertices.size())
                    throw std::invalid_argument("mesh triangle refers to vertex " + std::to_string(v) + " of " +
                                                std::to_string(m.vertices.size()));
        upload(m.vertices, &m.normals, scalars, layer.colour_map, layer.colour, true);
        g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);  // part of the VAO's state
        g.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(m.triangles.size() * 12), m.triangles.data(),
                     GL_STREAM_DRAW);
        g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(m.triangles.size() * 3), GL_UNSIGNED_INT, nullptr);
    }
    for (const LineLayer& layer : scene.lines) {
        if (!layer.lines || layer.lines->vertices.empty()) continue;
        const Polylines& p = *layer.lines;
        const std::vector<float>* scalars = layer.scalar.empty() ? nullptr : &p.vertex_scalars.at(layer.scalar);
        upload(p.vertices, nullptr, scalars, layer.colour_map, layer.colour, false);
        g.LineWidth(std::clamp(layer.width_px, 1.0f, line_width_max));
        std::vector<GLint> first;
        std::vector<GLsizei> counts;
        for (std::size_t l = 0; l + 1 < p.offsets.size(); ++l) {
            const std::uint32_t a = p.offsets[l], b = p.offsets[l + 1];
            if (b > p.vertices.size() || a > b)
                throw std::invalid_argument("polyline offsets are out of order or past the vertices");
            if (b - a >= 2) {
                first.push_back(static_cast<GLint>(a));
                counts.push_back(static_cast<GLsizei>(b - a));
            }
        }
        if (!first.empty())
            g.MultiDrawArrays(GL_LINE_STRIP, first.data(), counts.data(), static_cast<GLsizei>(first.size()));
    }
    g.ActiveTexture(GL_TEXTURE0);
    check_gl(g, "drawing meshes and lines");
}

void SlicingState::draw_volume(const VolumeScene& scene, const KeptTexture& texture, const gl::LocalFrame& frame,
                               const Mat4& mvp, const SliceStack& stack, const std::vector<std::array<float, 3>>& triangles) {
    const auto& g = gl;
    const Grid3& grid = scene.field->grid();
    if (triangles.empty()) return;  // a flat field, or nothing that shows

    g.UseProgram(volume_program);
    g.UniformMatrix4fv(g.GetUniformLocation(volume_program, "mvp"), 1, GL_FALSE, mvp.data());
    // tc_a = ((world_a - origin_a) / spacing'_a + 0.5) / n'_a with world = local * scale + centre,
    // spacing' the texture's own spacing over the same box; uniforms in texture order (z, y, x).
    float tc_scale[3] = {}, tc_offset[3] = {};
    for (std::size_t a = 0; a < 3; ++a) {
        const double n = static_cast<double>(texture.dims[a]);
        const double extent = static_cast<double>(grid.dims[a] - 1) * grid.spacing[a];
        const double sp = texture.dims[a] > 1 ? extent / (n - 1.0) : grid.spacing[a];
        tc_scale[2 - a] = static_cast<float>(frame.scale / (sp * n));
        tc_offset[2 - a] = static_cast<float>(((frame.centre[a] - grid.origin[a]) / sp + 0.5) / n);
    }
    g.Uniform3fv(g.GetUniformLocation(volume_program, "tc_scale"), 1, tc_scale);
    g.Uniform3fv(g.GetUniformLocation(volume_program, "tc_offset"), 1, tc_offset);
    const auto eye = frame.to_local(scene.camera.eye);
    g.Uniform3f(g.GetUniformLocation(volume_program, "eye"), eye[0], eye[1], eye[2]);
    g.Uniform3f(g.GetUniformLocation(volume_program, "forward"), static_cast<float>(stack.forward[0]),
                static_cast<float>(stack.forward[1]), static_cast<float>(stack.forward[2]));
    g.Uniform1f(g.GetUniformLocation(volume_program, "step_over_reference"),
                static_cast<float>(stack.step / scene.transfer.opacity_reference_length_m));
    g.Uniform1f(g.GetUniformLocation(volume_program, "step_local"), static_cast<float>(stack.step / frame.scale));
    g.Uniform1f(g.GetUniformLocation(volume_program, "image_height"), static_cast<float>(scene.height));
    const int mode = scene.compositing == Compositing::Preintegrated ? 0 : scene.compositing == Compositing::Point ? 1 : 2;
    g.Uniform1i(g.GetUniformLocation(volume_program, "mode"), mode);
    g.Uniform1i(g.GetUniformLocation(volume_program, "shading"), scene.shading ? 1 : 0);
    g.Uniform1i(g.GetUniformLocation(volume_program, "volume"), 0);
    g.Uniform1i(g.GetUniformLocation(volume_program, "lut"), 1);
    g.Uniform1i(g.GetUniformLocation(volume_program, "slabs"), 2);
    g.ActiveTexture(GL_TEXTURE0);
    g.BindTexture(GL_TEXTURE_3D, texture.name);
    g.ActiveTexture(GL_TEXTURE1);
    upload_lut(scene.transfer);
    if (mode == 0) {
        const PreintegratedTable table = preintegrate(scene.transfer, gl::kPreintegratedEntries);
        g.Uniform1f(g.GetUniformLocation(volume_program, "slab_entries"), static_cast<float>(table.n));
        g.ActiveTexture(GL_TEXTURE2);
        upload_slabs(table);
    }
    g.ActiveTexture(GL_TEXTURE0);

    g.BindVertexArray(vao);
    g.BindBuffer(GL_ARRAY_BUFFER, vbo_position);
    g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(triangles.size() * 12), triangles.data(), GL_STREAM_DRAW);
    g.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    g.EnableVertexAttribArray(0);
    g.DisableVertexAttribArray(1);
    g.DisableVertexAttribArray(2);
    g.Enable(GL_DEPTH_TEST);
    g.DepthFunc(GL_LESS);
    g.DepthMask(GL_FALSE);
    g.Enable(GL_BLEND);
    // Primitives are blended in submission order, which is farthest slice first.
    g.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(triangles.size()));
    g.DepthMask(GL_TRUE);
    check_gl(g, "drawing the volume slices");
}

std::vector<float> SlicingState::read_pixels(std::size_t w, std::size_t h) {
    const auto& g = gl;
    std::vector<float> pixels(w * h * 4);
    g.PixelStorei(GL_PACK_ALIGNMENT, 4);
    g.ReadPixels(0, 0, static_cast<GLsizei>(w), static_cast<GLsizei>(h), GL_RGBA, GL_FLOAT, pixels.data());
    check_gl(g, "reading the image back");
    return pixels;
}

// Float RGBA rows, bottom row first (GL's), to the Image's 8-bit rows, top row first.
Image to_image(const std::vector<float>& pixels, std::size_t w, std::size_t h) {
    Image img;
    img.width = w;
    img.height = h;
    img.rgba.resize(w * h * 4);
    tbb::parallel_for(std::size_t{0}, h, [&](std::size_t y) {
        const float* src = &pixels[(h - 1 - y) * w * 4];
        std::uint8_t* dst = &img.rgba[y * w * 4];
        for (std::size_t i = 0; i < w * 4; ++i) {
            const float x = std::isnan(src[i]) ? 0.0f : std::clamp(src[i], 0.0f, 1.0f);
            dst[i] = static_cast<std::uint8_t>(std::nearbyint(x * 255.0f));
        }
    });
    return img;
}

using Slot = std::unique_ptr<gl::RenderThread::Resources>;

// A kept texture pinned for one render; unpinned (on the render thread) when it goes out of scope.
class PinnedTexture {
public:
    PinnedTexture(gl::RenderThread& thread, KeptTexture* t) : thread_(thread), texture_(t) {}
    ~PinnedTexture() {
        if (!texture_) return;
        try {
            thread_.post([t = texture_](gl::Context& c, Slot& slot) { SlicingState::of(c, slot).release(t); });
        } catch (const std::exception&) {
            // The thread is gone, and its textures with it.
        }
    }
    PinnedTexture(const PinnedTexture&) = delete;
    PinnedTexture& operator=(const PinnedTexture&) = delete;
    KeptTexture* get() const { return texture_; }

private:
    gl::RenderThread& thread_;
    KeptTexture* texture_;
};

// Waits for an upload job before the buffer it reads goes away (also when classification throws).
struct PendingUpload {
    std::future<void> job;
    ~PendingUpload() {
        if (job.valid()) job.wait();
    }
    void finish() {
        if (job.valid()) job.get();
    }
};

struct TextureLimits {
    GLint max_3d_size = 0;
    KeptTexture* found = nullptr;
    std::shared_ptr<const gl::BrickRanges> bricks;  // the found texture's
};

// Classifies the field on the calling thread (TBB, in the caller's arena) and uploads it on the
// render thread, slab by slab: slab k+1 is classified while slab k is copied into the texture,
// through two small buffers (no field-sized temporary, whose page faults alone would cost as much
// as the copy). `pin` gets the new texture, complete. Returns the bricks' value ranges (null for a
// resampled texture).
std::shared_ptr<const gl::BrickRanges> classify_and_upload(gl::RenderThread& thread, const VolumeScene& scene,
                                                           GLint max_3d_size, std::optional<PinnedTexture>& pin) {
    const ScalarField3D& f = *scene.field;
    const TransferFunction& tf = scene.transfer;
    std::vector<std::string> warnings;
    TexturePrecision p = scene.precision;
    if (p == TexturePrecision::U8 && has_nan(f)) {
        p = TexturePrecision::F16;  // the contract: U8 cannot store NaN, which must stay transparent
        warnings.push_back("the field has NaN values: uploaded as a 16-bit float texture instead of 8-bit");
    }
    const Dims3 dims = f.grid().dims;
    const std::size_t bpt = texel_bytes(p);
    const Dims3 td = texture_dims(dims, bpt, max_3d_size);
    const GLint internal = p == TexturePrecision::U8 ? GL_R8 : p == TexturePrecision::F16 ? GL_R16F : GL_R32F;
    const GLenum type = p == TexturePrecision::U8 ? GL_UNSIGNED_BYTE : p == TexturePrecision::F16 ? GL_HALF_FLOAT : GL_FLOAT;
    if (td != dims) {
        std::ostringstream s;
        s << "the field (" << dims[0] << " x " << dims[1] << " x " << dims[2] << ") exceeds the 3D texture limits ("
          << max_3d_size << " per side, " << kMaxVolumeTextureBytes / (1 << 20) << " MiB): resampled trilinearly to "
          << td[0] << " x " << td[1] << " x " << td[2] << " over the same box";
        warnings.push_back(s.str());
    }
    KeptTexture* texture = thread.call([&](gl::Context& c, Slot& slot) {
        SlicingState& state = SlicingState::of(c, slot);
        const auto& g = state.gl;
        auto t = std::make_unique<KeptTexture>();
        g.GenTextures(1, &t->name);
        g.BindTexture(GL_TEXTURE_3D, t->name);
        // Field storage is C order with z fastest: texture width = z, height = y, depth = x.
        g.TexImage3D(GL_TEXTURE_3D, 0, internal, static_cast<GLsizei>(td[2]), static_cast<GLsizei>(td[1]),
                     static_cast<GLsizei>(td[0]), 0, GL_RED, type, nullptr);
        if (g.GetError() != GL_NO_ERROR) {
            g.DeleteTextures(1, &t->name);
            throw std::runtime_error(std::string("OpenGL: allocating the ") + precision_label(p) + " 3D texture of " +
                                     std::to_string(td[0]) + " x " + std::to_string(td[1]) + " x " +
                                     std::to_string(td[2]) + " failed (out of memory?)");
        }
        t->pins = 1;
        t->dims = td;
        t->bytes = td[0] * td[1] * td[2] * bpt;
        state.textures.push_back(std::move(t));
        return state.textures.back().get();
    });
    pin.emplace(thread, texture);
    // Copies `planes` x-planes from x0 on; the job reads `data` until its future is ready.
    auto upload = [&thread, texture, td, type](const std::uint8_t* data, std::size_t x0, std::size_t planes) {
        return thread.post([=](gl::Context& c, Slot& slot) {
            const auto& g = SlicingState::of(c, slot).gl;
            g.BindTexture(GL_TEXTURE_3D, texture->name);
            g.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
            g.TexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, static_cast<GLint>(x0), static_cast<GLsizei>(td[2]),
                            static_cast<GLsizei>(td[1]), static_cast<GLsizei>(planes), GL_RED, type, data);
            check_gl(g, "uploading a slab of the 3D texture");
        });
    };
    if (td == dims) {
        const std::size_t plane = td[1] * td[2];
        const std::size_t slab = std::clamp<std::size_t>((std::size_t{8} << 20) / (plane * bpt), 1, td[0]);
        std::vector<std::uint8_t> buffers[2] = {std::vector<std::uint8_t>(slab * plane * bpt),
                                                std::vector<std::uint8_t>(slab * plane * bpt)};
        auto classify = [&](std::size_t x0, std::vector<std::uint8_t>& out) {
            const std::size_t begin = x0 * plane, end = std::min(td[0], x0 + slab) * plane;
            f.visit([&](const auto& v) {
                tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 1 << 14), [&](const auto& r) {
                    gl::classify(tf, p, v.data() + r.begin(), r.size(), &out[(r.begin() - begin) * bpt]);
                });
            });
        };
        classify(0, buffers[0]);
        for (std::size_t x0 = 0, b = 0; x0 < td[0]; x0 += slab, b ^= 1) {
            PendingUpload pending{upload(buffers[b].data(), x0, std::min(slab, td[0] - x0))};
            if (x0 + slab < td[0]) classify(x0 + slab, buffers[b ^ 1]);
            pending.finish();
        }
    } else {
        std::vector<std::uint8_t> texels(td[0] * td[1] * td[2] * bpt);
        // Trilinear interpolation of the normalised values (what the texture filter does anyway).
        auto coord = [&](std::size_t a, std::size_t i, std::size_t& i0, float& w) {
            const double x = td[a] > 1 ? static_cast<double>(i) * static_cast<double>(dims[a] - 1) /
                                             static_cast<double>(td[a] - 1)
                                       : 0.0;
            i0 = std::min(static_cast<std::size_t>(x), dims[a] >= 2 ? dims[a] - 2 : 0);
            w = dims[a] >= 2 ? static_cast<float>(x - static_cast<double>(i0)) : 0.0f;
        };
        tbb::parallel_for(std::size_t{0}, td[0], [&](std::size_t i) {
            std::size_t i0 = 0, j0 = 0, k0 = 0;
            float wi = 0, wj = 0, wk = 0;
            coord(0, i, i0, wi);
            const std::size_t i1 = std::min(i0 + 1, dims[0] - 1);
            for (std::size_t j = 0; j < td[1]; ++j) {
                coord(1, j, j0, wj);
                const std::size_t j1 = std::min(j0 + 1, dims[1] - 1);
                for (std::size_t k = 0; k < td[2]; ++k) {
                    coord(2, k, k0, wk);
                    const std::size_t k1 = std::min(k0 + 1, dims[2] - 1);
                    auto t = [&](std::size_t a, std::size_t b, std::size_t c) {
                        return tf.normalized(f.value(a, b, c));
                    };
                    const float c00 = t(i0, j0, k0) * (1 - wk) + t(i0, j0, k1) * wk;
                    const float c01 = t(i0, j1, k0) * (1 - wk) + t(i0, j1, k1) * wk;
                    const float c10 = t(i1, j0, k0) * (1 - wk) + t(i1, j0, k1) * wk;
                    const float c11 = t(i1, j1, k0) * (1 - wk) + t(i1, j1, k1) * wk;
                    const float c0 = c00 * (1 - wj) + c01 * wj, c1 = c10 * (1 - wj) + c11 * wj;
                    gl::store_normalized(c0 * (1 - wi) + c1 * wi, p, &texels[((i * td[1] + j) * td[2] + k) * bpt]);
                }
            }
        });
        upload(texels.data(), 0, td[0]).get();  // texels outlive the job
    }
    std::shared_ptr<const gl::BrickRanges> bricks;
    if (td == dims) bricks = std::make_shared<const gl::BrickRanges>(gl::brick_ranges(f, tf, p));
    const std::size_t budget = kept_texture_budget_bytes();
    thread.call([&](gl::Context& c, Slot& slot) {
        SlicingState& state = SlicingState::of(c, slot);
        const auto& g = state.gl;
        g.BindTexture(GL_TEXTURE_3D, texture->name);
        g.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        g.TexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
            g.TexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
        check_gl(g, std::string("uploading the ").append(precision_label(p)).append(" 3D texture").c_str());
        texture->field = scene.field.get();
        texture->field_alive = scene.field;
        texture->lo = tf.lo;
        texture->hi = tf.hi;
        texture->scale = tf.scale;
        texture->threshold = tf.linear_threshold;
        texture->requested = scene.precision;
        texture->uploaded = p;
        texture->warnings = warnings;
        texture->bricks = bricks;
        texture->last_use = ++state.clock;
        texture->complete = true;
        state.evict(budget, texture);
    });
    return bricks;
}

}  // namespace

std::size_t kept_texture_budget_bytes() {
    if (const char* env = env_setting("PLASMAFLOW_GL_TEXTURE_MB")) {
        char* end = nullptr;
        const double mb = std::strtod(env, &end);
        if (end != env && mb >= 0.0) return static_cast<std::size_t>(mb * (1 << 20));
    }
    return kDefaultKeptTextureBytes;
}

void drop_kept_textures() {
    try {
        gl::RenderThread::instance().call([](gl::Context& c, Slot& slot) { SlicingState::of(c, slot).evict(0, nullptr); });
    } catch (const std::runtime_error&) {
        // No GL here: nothing is kept.
    }
}

KeptTextures kept_textures() {
    try {
        return gl::RenderThread::instance().call([](gl::Context& c, Slot& slot) {
            KeptTextures k;
            for (const auto& t : SlicingState::of(c, slot).textures)
                if (t->complete) ++k.count, k.bytes += t->bytes;
            return k;
        });
    } catch (const std::runtime_error&) {
        return {};
    }
}

Image render_slicing(const VolumeScene& scene, SlicingReport* report) {
    validate(scene);
    SlicingReport local_report;
    SlicingReport& r = report ? *report : local_report;
    r = SlicingReport{};
    double started_s = 0.0;
    gl::RenderThread& thread = gl::RenderThread::instance(&started_s);
    r.context_s = started_s;
    r.context = thread.description();

    auto t0 = Clock::now();
    std::optional<PinnedTexture> pin;
    std::shared_ptr<const gl::BrickRanges> bricks;
    if (scene.field) {
        const TextureLimits limits = thread.call([&](gl::Context& c, Slot& slot) {
            SlicingState& state = SlicingState::of(c, slot);
            KeptTexture* found = state.find(scene);
            return TextureLimits{state.max_3d_size, found, found ? found->bricks : nullptr};
        });
        if (limits.found) {
            pin.emplace(thread, limits.found);
            bricks = limits.bricks;
        } else {
            bricks = classify_and_upload(thread, scene, limits.max_3d_size, pin);
        }
        r.uploaded = limits.found == nullptr;
    }
    r.upload_s = r.uploaded ? seconds_since(t0) : 0.0;

    // The slices' polygons, on this thread (TBB): cut to the bricks that show something when that
    // leaves out enough of the box to pay for the extra polygons.
    const auto tg = Clock::now();
    const gl::LocalFrame frame = gl::local_frame(scene.camera);
    SliceStack stack;
    std::vector<std::array<float, 3>> slice_tris;
    if (scene.field) {
        Vec3 box_min{}, box_max{};
        field_box(scene.field->grid(), box_min, box_max);
        stack = slice_stack(scene.camera, box_min, box_max, scene.slices);
        bool cut = false;
        if (bricks && scene.empty_space_levels > 0.0) {
            const gl::DrawnBricks drawn = gl::drawn_bricks(*bricks, scene, stack);
            r.bricks_total = drawn.drawn.size();
            r.bricks_drawn = drawn.drawn_count;
            if (r.bricks_drawn * 10 < r.bricks_total * 9) {
                slice_tris = gl::brick_slice_triangles(scene.camera, scene.field->grid(), drawn, stack, frame);
                cut = true;
            }
        }
        if (!cut) slice_tris = gl::slice_triangles(scene.camera, box_min, box_max, stack, frame);
    }
    r.geometry_s = seconds_since(tg);

    struct Drawn {
        std::vector<float> pixels;
        double draw_s = 0.0, readback_s = 0.0;
        Dims3 texture_dims{0, 0, 0};
        TexturePrecision precision = TexturePrecision::F32;
        std::vector<std::string> warnings;
    };
    KeptTexture* texture = pin ? pin->get() : nullptr;
    Drawn d = thread.call([&](gl::Context& c, Slot& slot) {
        SlicingState& s = SlicingState::of(c, slot);
        const auto& g = s.gl;
        Drawn out;
        if (texture) {
            out.texture_dims = texture->dims;
            out.precision = texture->uploaded;
            out.warnings = texture->warnings;
        }
        auto t = Clock::now();
        s.ensure_framebuffer(scene.width, scene.height);
        g.Viewport(0, 0, static_cast<GLsizei>(scene.width), static_cast<GLsizei>(scene.height));
        g.ClearColor(scene.background[0], scene.background[1], scene.background[2], scene.background[3]);
        g.ClearDepth(1.0);
        g.DepthMask(GL_TRUE);
        g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        // "over" of non-premultiplied colour: C = a c + (1 - a) C_behind, A = a + (1 - a) A_behind.
        g.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        g.Disable(GL_CULL_FACE);
        const double aspect = static_cast<double>(scene.width) / static_cast<double>(scene.height);
        const Mat4 mvp = gl::local_view_projection(scene.camera, frame, aspect);
        if (!scene.meshes.empty() || !scene.lines.empty()) s.draw_surfaces(scene, frame, mvp);
        if (texture) s.draw_volume(scene, *texture, frame, mvp, stack, slice_tris);
        g.Finish();
        out.draw_s = seconds_since(t);
        t = Clock::now();
        out.pixels = s.read_pixels(scene.width, scene.height);
        out.readback_s = seconds_since(t);
        return out;
    });
    r.texture_dims = d.texture_dims;
    r.precision = d.precision;
    r.warnings = std::move(d.warnings);
    r.draw_s = d.draw_s;
    const auto t1 = Clock::now();
    Image img = to_image(d.pixels, scene.width, scene.height);
    r.readback_s = d.readback_s + seconds_since(t1);
    return img;
}

std::optional<std::string> gl_unavailable_reason() {
    try {
        gl::RenderThread::instance();
        return std::nullopt;
    } catch (const std::exception& e) {
        return std::string("no OpenGL 3.3 core context: ") + e.what();
    }
}

}  // namespace pf::render
