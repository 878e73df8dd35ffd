// OSMesa renderer (docs/design.md "Modules and dependencies"): one pass, three colour attachments.
//
// Why metric depth is written by the fragment shader instead of read from the depth buffer:
// a perspective depth buffer stores z_ndc = a + b / z, whose inversion loses precision
// quadratically with distance; the camera-frame z interpolated perspective-correctly is exact
// for planar triangles (z is affine over each of them), so every covered pixel holds the depth
// of its triangle at the pixel-centre ray to float precision (~0.1 µm at 1 m). The depth
// buffer is still used, only for visibility.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "clothloop/render/renderer.h"

namespace clothloop {
namespace {

constexpr const char* vertex_shader_source = R"(#version 330 core
layout(location = 0) in vec3 position;   // world frame (m)
layout(location = 1) in vec3 normal;     // world frame, not necessarily unit
uniform mat4 world_to_clip;
uniform vec4 camera_z_row;               // third row of world-to-camera: camera z = dot(row, p)
out float camera_z;
out vec3 world_normal;
void main() {
  vec4 p = vec4(position, 1.0);
  gl_Position = world_to_clip * p;
  camera_z = dot(camera_z_row, p);
  world_normal = normal;
}
)";

constexpr const char* fragment_shader_source = R"(#version 330 core
in float camera_z;
in vec3 world_normal;
uniform vec3 base_colour;      // RGB in [0, 1]
uniform vec3 light_direction;  // unit vector towards the light (world frame)
uniform float ambient;
uniform float is_cloth;        // 1 for the cloth, 0 for the table
layout(location = 0) out vec4 colour;
layout(location = 1) out float depth_m;
layout(location = 2) out float cloth_mask;
void main() {
  float len = length(world_normal);
  // abs(): the cloth is double-sided, whichever face the camera sees is lit the same way.
  float lambert = len > 0.0 ? abs(dot(world_normal / len, light_direction)) : 1.0;
  colour = vec4(base_colour * (ambient + (1.0 - ambient) * lambert), 1.0);
  depth_m = camera_z;
  cloth_mask = is_cloth;
}
)";

// Colours (RGB): a blue cloth on a light wooden table, distinct in every channel.
constexpr float cloth_colour[3] = {0.20f, 0.42f, 0.85f};
constexpr float table_colour[3] = {0.80f, 0.70f, 0.52f};
constexpr float background_colour[4] = {0.12f, 0.12f, 0.12f, 1.0f};
constexpr float ambient_level = 0.25f;

GLuint compile_shader(GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {0};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string("renderer: shader compilation failed: ") + log);
  }
  return shader;
}

}  // namespace

struct Renderer::Impl {
  OSMesaContext context = nullptr;
  unsigned char dummy_buffer[4] = {0, 0, 0, 0};  // OSMesa needs a buffer; we draw into the FBO
  int width = 0, height = 0;
  GLuint program = 0;
  GLint u_world_to_clip = -1, u_camera_z_row = -1, u_base_colour = -1, u_light = -1,
        u_ambient = -1, u_is_cloth = -1;
  GLuint cloth_vao = 0, cloth_vbo = 0, cloth_ebo = 0;
  GLuint table_vao = 0, table_vbo = 0;
  GLuint framebuffer = 0;
  GLuint colour_rb = 0, depth_m_rb = 0, mask_rb = 0, zbuffer_rb = 0;
  size_t cloth_vbo_floats = 0;
  std::vector<std::array<int, 3>> uploaded_faces;  // what cloth_ebo holds
  std::vector<float> vertices;                     // scratch: x y z nx ny nz per node
  std::vector<Eigen::Vector3d> normals;            // scratch

  void make_current() {
    if (OSMesaGetCurrentContext() != context &&
        !OSMesaMakeCurrent(context, dummy_buffer, GL_UNSIGNED_BYTE, 1, 1))
      throw std::runtime_error("renderer: OSMesaMakeCurrent failed");
  }

  void create_program() {
    const GLuint vs = compile_shader(GL_VERTEX_SHADER, vertex_shader_source);
    const GLuint fs = compile_shader(GL_FRAGMENT_SHADER, fragment_shader_source);
    program = glCreateProgram();
    glAttachShader(program, vs);
    glAttachShader(program, fs);
    glLinkProgram(program);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[2048] = {0};
      glGetProgramInfoLog(program, sizeof log, nullptr, log);
      throw std::runtime_error(std::string("renderer: shader linking failed: ") + log);
    }
    u_world_to_clip = glGetUniformLocation(program, "world_to_clip");
    u_camera_z_row = glGetUniformLocation(program, "camera_z_row");
    u_base_colour = glGetUniformLocation(program, "base_colour");
    u_light = glGetUniformLocation(program, "light_direction");
    u_ambient = glGetUniformLocation(program, "ambient");
    u_is_cloth = glGetUniformLocation(program, "is_cloth");
  }

  static void describe_vertex_layout() {
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                          reinterpret_cast<const void*>(3 * sizeof(float)));
  }

  void create_buffers() {
    glGenVertexArrays(1, &cloth_vao);
    glGenBuffers(1, &cloth_vbo);
    glGenBuffers(1, &cloth_ebo);
    glBindVertexArray(cloth_vao);
    glBindBuffer(GL_ARRAY_BUFFER, cloth_vbo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, cloth_ebo);
    describe_vertex_layout();
    glGenVertexArrays(1, &table_vao);
    glGenBuffers(1, &table_vbo);
    glBindVertexArray(table_vao);
    glBindBuffer(GL_ARRAY_BUFFER, table_vbo);
    glBufferData(GL_ARRAY_BUFFER, 36 * 6 * sizeof(float), nullptr, GL_DYNAMIC_DRAW);
    describe_vertex_layout();
    glBindVertexArray(0);
  }

  void delete_framebuffer() {
    if (framebuffer) glDeleteFramebuffers(1, &framebuffer);
    GLuint rbs[4] = {colour_rb, depth_m_rb, mask_rb, zbuffer_rb};
    if (colour_rb) glDeleteRenderbuffers(4, rbs);
    framebuffer = colour_rb = depth_m_rb = mask_rb = zbuffer_rb = 0;
  }

  void create_framebuffer(int w, int h) {
    delete_framebuffer();
    width = w;
    height = h;
    glGenFramebuffers(1, &framebuffer);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
    const auto attach = [&](GLuint& rb, GLenum format, GLenum attachment) {
      glGenRenderbuffers(1, &rb);
      glBindRenderbuffer(GL_RENDERBUFFER, rb);
      glRenderbufferStorage(GL_RENDERBUFFER, format, w, h);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, rb);
    };
    attach(colour_rb, GL_RGBA8, GL_COLOR_ATTACHMENT0);
    attach(depth_m_rb, GL_R32F, GL_COLOR_ATTACHMENT1);
    attach(mask_rb, GL_R8, GL_COLOR_ATTACHMENT2);
    attach(zbuffer_rb, GL_DEPTH_COMPONENT32F, GL_DEPTH_ATTACHMENT);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("renderer: framebuffer incomplete (status " + std::to_string(status) + ")");
    const GLenum draw_buffers[3] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, draw_buffers);
  }

  // Cloth vertices with area-weighted node normals (smooth shading of the wrinkles).
  void fill_cloth_vertices(const ClothMesh& cloth) {
    const size_t n = cloth.positions.size();
    normals.assign(n, Eigen::Vector3d::Zero());
    for (const auto& f : cloth.faces) {
      for (int index : f)
        if (index < 0 || size_t(index) >= n)
          throw std::invalid_argument("renderer: cloth face index " + std::to_string(index) +
                                      " outside the " + std::to_string(n) + " nodes");
      const Eigen::Vector3d& a = cloth.positions[size_t(f[0])];
      const Eigen::Vector3d face_normal =  // length = 2 × area: the area weighting
          (cloth.positions[size_t(f[1])] - a).cross(cloth.positions[size_t(f[2])] - a);
      for (int index : f) normals[size_t(index)] += face_normal;
    }
    vertices.resize(n * 6);
    for (size_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        vertices[6 * i + size_t(k)] = float(cloth.positions[i][k]);
        vertices[6 * i + 3 + size_t(k)] = float(normals[i][k]);
      }
    }
  }

  void upload_cloth(const ClothMesh& cloth) {
    glBindVertexArray(cloth_vao);
    glBindBuffer(GL_ARRAY_BUFFER, cloth_vbo);
    if (vertices.size() != cloth_vbo_floats) {
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data(),
                   GL_DYNAMIC_DRAW);
      cloth_vbo_floats = vertices.size();
    } else if (!vertices.empty()) {
      glBufferSubData(GL_ARRAY_BUFFER, 0, GLsizeiptr(vertices.size() * sizeof(float)), vertices.data());
    }
    // Topology rarely changes within an episode: upload indices only when it does.
    if (cloth.faces != uploaded_faces) {
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(cloth.faces.size() * sizeof(cloth.faces[0])),
                   cloth.faces.data(), GL_STATIC_DRAW);
      uploaded_faces = cloth.faces;
    }
  }

  void upload_table(const std::array<Eigen::Vector3d, 8>& c) {
    // Six faces of the box as two triangles each, with outward face normals.
    static constexpr int quads[6][4] = {{0, 1, 2, 3}, {4, 7, 6, 5}, {0, 4, 5, 1},
                                        {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}};
    float data[36 * 6];
    int k = 0;
    for (const auto& q : quads) {
      const Eigen::Vector3d normal = (c[size_t(q[1])] - c[size_t(q[0])]).cross(c[size_t(q[2])] - c[size_t(q[0])]);
      for (int corner : {q[0], q[1], q[2], q[0], q[2], q[3]}) {
        for (int a = 0; a < 3; ++a) data[k++] = float(c[size_t(corner)][a]);
        for (int a = 0; a < 3; ++a) data[k++] = float(normal[a]);
      }
    }
    glBindBuffer(GL_ARRAY_BUFFER, table_vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof data, data);
  }
};

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width < 1 || height < 1)
    throw std::invalid_argument("renderer: image size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  // Software rendering only: OSMesa never touches a display server, so DISPLAY is irrelevant.
  const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0,
                            OSMESA_STENCIL_BITS, 0, OSMESA_ACCUM_BITS, 0,
                            OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  impl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (!impl_->context)
    throw std::runtime_error("renderer: OSMesa could not create an OpenGL 3.3 core context");
  impl_->make_current();
  impl_->create_program();
  impl_->create_buffers();
  impl_->create_framebuffer(width, height);
  if (const GLenum error = glGetError(); error != GL_NO_ERROR)
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(error) + " during set-up");
}

Renderer::~Renderer() {
  if (!impl_ || !impl_->context) return;
  if (OSMesaGetCurrentContext() == impl_->context ||
      OSMesaMakeCurrent(impl_->context, impl_->dummy_buffer, GL_UNSIGNED_BYTE, 1, 1)) {
    impl_->delete_framebuffer();
    glDeleteBuffers(1, &impl_->cloth_vbo);
    glDeleteBuffers(1, &impl_->cloth_ebo);
    glDeleteBuffers(1, &impl_->table_vbo);
    glDeleteVertexArrays(1, &impl_->cloth_vao);
    glDeleteVertexArrays(1, &impl_->table_vao);
    glDeleteProgram(impl_->program);
    // Unbind first: a context destroyed while current keeps its window-system framebuffer
    // referenced, which LeakSanitizer reports as one leak per renderer.
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  }
  OSMesaDestroyContext(impl_->context);
}

int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }

RenderResult Renderer::render(const ClothMesh& cloth, const Table& table, const Camera& camera) {
  RenderResult result;
  render(cloth, table, camera, result);
  return result;
}

void Renderer::render(const ClothMesh& cloth, const Table& table, const Camera& camera,
                      RenderResult& result) {
  Impl& gl = *impl_;
  if (camera.width < 1 || camera.height < 1 || !(camera.fx > 0) || !(camera.fy > 0))
    throw std::invalid_argument("renderer: camera needs a positive size and focal lengths");
  gl.make_current();
  if (camera.width != gl.width || camera.height != gl.height)
    gl.create_framebuffer(camera.width, camera.height);
  const int w = gl.width, h = gl.height;

  gl.fill_cloth_vertices(cloth);
  const std::array<Eigen::Vector3d, 8> corners = table.corners_W();

  // Near and far planes hug the scene: the z-buffer then resolves layers far thinner than the
  // cloth thickness (it decides visibility only; metric depth comes from the shader).
  const Eigen::Isometry3d world_to_camera = camera.camera_to_world.inverse();
  double z_min = std::numeric_limits<double>::infinity(), z_max = -z_min;
  const auto extend = [&](const Eigen::Vector3d& p) {
    const double z = world_to_camera.matrix().row(2).dot(p.homogeneous());
    z_min = std::min(z_min, z);
    z_max = std::max(z_max, z);
  };
  for (const auto& p : cloth.positions) extend(p);
  for (const auto& p : corners) extend(p);
  const double far_plane = std::max(z_max, 1e-3) * 1.05 + 1e-3;
  const double near_plane = z_min > 0 ? 0.95 * z_min : std::max(1e-4, 1e-3 * far_plane);

  // OpenCV pinhole -> clip space. A window coordinate is x_w = (x_ndc + 1) W / 2 and pixel u
  // covers [u, u + 1) in window coordinates with its centre at u + 0.5, so OpenCV pixel u
  // (centre at integer u) maps to x_w = u + 0.5. With camera y pointing down, window row 0
  // is image row 0, and glReadPixels returns rows top-down without a flip.
  Eigen::Matrix4d projection = Eigen::Matrix4d::Zero();
  projection(0, 0) = 2.0 * camera.fx / w;
  projection(0, 2) = (2.0 * camera.cx + 1.0) / w - 1.0;
  projection(1, 1) = 2.0 * camera.fy / h;
  projection(1, 2) = (2.0 * camera.cy + 1.0) / h - 1.0;
  projection(2, 2) = (far_plane + near_plane) / (far_plane - near_plane);
  projection(2, 3) = -2.0 * far_plane * near_plane / (far_plane - near_plane);
  projection(3, 2) = 1.0;
  const Eigen::Matrix4f world_to_clip = (projection * world_to_camera.matrix()).cast<float>();
  const Eigen::Vector4f camera_z_row = world_to_camera.matrix().row(2).transpose().cast<float>();
  // An oblique light (about 45° elevation) so that wrinkles of a few millimetres show in the
  // shading; a light straight above would make small slopes nearly invisible.
  const Eigen::Vector3f light = Eigen::Vector3f(0.45f, 0.55f, 0.75f).normalized();

  glBindFramebuffer(GL_FRAMEBUFFER, gl.framebuffer);
  glViewport(0, 0, w, h);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);  // the cloth is double-sided; the box is closed anyway
  const float no_depth[4] = {std::numeric_limits<float>::quiet_NaN(), 0, 0, 0};
  const float no_cloth[4] = {0, 0, 0, 0};
  glClearBufferfv(GL_COLOR, 0, background_colour);
  glClearBufferfv(GL_COLOR, 1, no_depth);
  glClearBufferfv(GL_COLOR, 2, no_cloth);
  const float farthest = 1.0f;
  glClearBufferfv(GL_DEPTH, 0, &farthest);

  glUseProgram(gl.program);
  glUniformMatrix4fv(gl.u_world_to_clip, 1, GL_FALSE, world_to_clip.data());
  glUniform4fv(gl.u_camera_z_row, 1, camera_z_row.data());
  glUniform3fv(gl.u_light, 1, light.data());
  glUniform1f(gl.u_ambient, ambient_level);

  // Table first, pushed slightly back in the z-buffer so that cloth lying exactly on the top
  // face (a node at z = 0) wins the tie and is seen; its metric depth is unaffected.
  gl.upload_table(corners);
  glUniform3fv(gl.u_base_colour, 1, table_colour);
  glUniform1f(gl.u_is_cloth, 0.0f);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.0f, 4.0f);
  glBindVertexArray(gl.table_vao);
  glDrawArrays(GL_TRIANGLES, 0, 36);
  glDisable(GL_POLYGON_OFFSET_FILL);

  gl.upload_cloth(cloth);
  if (!cloth.faces.empty()) {
    glUniform3fv(gl.u_base_colour, 1, cloth_colour);
    glUniform1f(gl.u_is_cloth, 1.0f);
    glDrawElements(GL_TRIANGLES, GLsizei(cloth.faces.size() * 3), GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);

  result.depth.create(h, w);
  result.cloth_mask.create(h, w);
  result.rgb.create(h, w);
  result.camera = camera;
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, result.depth.data);
  glReadBuffer(GL_COLOR_ATTACHMENT2);
  glReadPixels(0, 0, w, h, GL_RED, GL_UNSIGNED_BYTE, result.cloth_mask.data);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, w, h, GL_BGR, GL_UNSIGNED_BYTE, result.rgb.data);
  if (const GLenum error = glGetError(); error != GL_NO_ERROR)
    throw std::runtime_error("renderer: OpenGL error " + std::to_string(error) + " while rendering");
}

}  // namespace clothloop
