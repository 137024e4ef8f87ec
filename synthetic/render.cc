#include "synthetic/render.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/angles.h"
#include "core/error.h"
#include "core/kinematics.h"
#include "synthetic/lens_rays.h"

namespace hb {

const OptionFields<RenderOptions>& RenderOptions::Fields() {
  using O = RenderOptions;
  static const auto* f =
      &(*new OptionFields<O>("RenderOptions"))
           .Add("scale_down", &O::scale_down, "", "output image = camera size / scale_down",
                Rule::AtLeast(1))
           .Add("every_nth_frame", &O::every_nth_frame, "", "render frames 0, n, 2n, ...",
                Rule::AtLeast(1))
           .Add("oversample", &O::oversample, "",
                "source pinhole focal = oversample * camera fx / scale_down",
                Rule::Range(0.25, 4))
           .Add("ray_grid_px", &O::ray_grid_px, "px",
                "spacing of the exact mrcal unprojections, camera pixels", Rule::Range(0.25, 64))
           .Add("margin_px", &O::margin_px, "px", "border around the source pinhole image",
                Rule::Range(0, 256))
           .Add("max_half_fov_deg", &O::max_half_fov_deg, "deg",
                "widest ray angle off axis that one pinhole render covers",
                Rule::Range(1, 85))
           .Add("max_source_px", &O::max_source_px, "px", "largest source image side",
                Rule::Range(64, 16384))
           .Add("multisamples", &O::multisamples, "", "MSAA samples (0 = none)",
                Rule::Range(0, 16))
           .Add("near_m", &O::near_m, "m", "near clipping distance", Rule::Positive())
           .Add("far_m", &O::far_m, "m", "far clipping distance", Rule::Positive())
           .Add("show_sites", &O::show_sites, "", "draw the model's sites")
           .Add("write_png", &O::write_png, "", "write one PNG per camera and frame")
           .Add("write_video", &O::write_video, "", "write one video per camera")
           .Add("video_fourcc", &O::video_fourcc, "",
                "four-character code of the video codec (MJPG in .avi)")
           .Add("video_fps_hz", &O::video_fps_hz, "Hz", "frame rate written into the video",
                Rule::Positive());
  return *f;
}

void RenderOptions::Check() const {
  Fields().Check(*this);
  if (far_m <= near_m)
    HB_THROW("RenderOptions::far_m = ", FormatDouble(far_m),
             ". Violated constraint: far_m > near_m (", FormatDouble(near_m), ")");
  if (video_fourcc.size() != 4)
    HB_THROW("RenderOptions::video_fourcc = '", video_fourcc,
             "'. Violated constraint: video_fourcc has 4 characters, e.g. MJPG");
}

namespace {

// One EGL display for the process, made once (eglInitialize is per display).
struct EglDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string error;  // why no display, when display == EGL_NO_DISPLAY
};

const EglDisplay& GetEglDisplay() {
  static EglDisplay result;
  static std::once_flag once;
  std::call_once(once, [] {
    auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display) {
      result.error = "eglGetPlatformDisplayEXT is not available (EGL_EXT_platform_base missing)";
      return;
    }
    std::vector<std::string> tried;
    auto try_display = [&](EGLenum platform, void* native, const char* name) {
      EGLDisplay d = get_platform_display(platform, native, nullptr);
      EGLint major = 0, minor = 0;
      if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
        result.display = d;
        return true;
      }
      char code[32];
      std::snprintf(code, sizeof code, "0x%04x", eglGetError());
      tried.push_back(StrCat(name, " (EGL error ", code, ")"));
      return false;
    };
    // Mesa's surfaceless platform first: it needs no X server and no GPU.
    if (try_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY,
                    "EGL_PLATFORM_SURFACELESS_MESA"))
      return;
    // Then the EGL devices (a GPU driver's, or Mesa's software device).
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(
        eglGetProcAddress("eglQueryDevicesEXT"));
    if (query_devices) {
      EGLDeviceEXT devices[16];
      EGLint num_devices = 0;
      if (query_devices(16, devices, &num_devices)) {
        for (EGLint i = 0; i < num_devices; ++i)
          if (try_display(EGL_PLATFORM_DEVICE_EXT, devices[i],
                          StrCat("EGL_PLATFORM_DEVICE_EXT device ", i).c_str()))
            return;
      }
    } else {
      tried.push_back("EGL_PLATFORM_DEVICE_EXT (eglQueryDevicesEXT missing)");
    }
    result.error = StrCat("no EGL display could be created; tried ", Join(tried, ", "),
                          ". Headless rendering needs Mesa's EGL (Debian: libegl-mesa0 "
                          "libgl1-mesa-dri) or a GPU driver with EGL");
  });
  return result;
}

// An OpenGL (compatibility profile) context on the process's display, with no
// surface: MuJoCo renders into its own offscreen framebuffer.
EGLContext MakeEglContext() {
  const EglDisplay& egl = GetEglDisplay();
  if (egl.display == EGL_NO_DISPLAY) HB_THROW("Rendering: ", egl.error);
  const EGLint with_pbuffer[] = {EGL_RED_SIZE,        8, EGL_GREEN_SIZE,      8,
                                 EGL_BLUE_SIZE,       8, EGL_ALPHA_SIZE,      8,
                                 EGL_DEPTH_SIZE,      24, EGL_STENCIL_SIZE,   8,
                                 EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                 EGL_PBUFFER_BIT,     EGL_NONE};
  const EGLint any_surface[] = {EGL_RED_SIZE,        8, EGL_GREEN_SIZE,   8,
                                EGL_BLUE_SIZE,       8, EGL_DEPTH_SIZE,   24,
                                EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config;
  EGLint num_configs = 0;
  if (!eglChooseConfig(egl.display, with_pbuffer, &config, 1, &num_configs) ||
      num_configs < 1) {
    if (!eglChooseConfig(egl.display, any_surface, &config, 1, &num_configs) ||
        num_configs < 1)
      HB_THROW("Rendering: no EGL config with 8-bit RGB, 24-bit depth and desktop OpenGL");
  }
  if (!eglBindAPI(EGL_OPENGL_API)) HB_THROW("Rendering: eglBindAPI(EGL_OPENGL_API) failed");
  EGLContext context = eglCreateContext(egl.display, config, EGL_NO_CONTEXT, nullptr);
  if (context == EGL_NO_CONTEXT) {
    char code[32];
    std::snprintf(code, sizeof code, "0x%04x", eglGetError());
    HB_THROW("Rendering: eglCreateContext failed (EGL error ", code, ")");
  }
  return context;
}

void MakeCurrent(EGLContext context) {
  if (!eglMakeCurrent(GetEglDisplay().display, EGL_NO_SURFACE, EGL_NO_SURFACE, context))
    HB_THROW("Rendering: eglMakeCurrent failed (EGL_KHR_surfaceless_context missing?)");
}

std::string SafeFileName(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.'))
      c = '_';
  if (out.empty() || out == "." || out == "..") out = "camera";
  return out;
}

}  // namespace

bool EglAvailable(std::string* why) {
  const EglDisplay& egl = GetEglDisplay();
  if (egl.display == EGL_NO_DISPLAY) {
    if (why) *why = egl.error;
    return false;
  }
  try {
    EGLContext context = MakeEglContext();
    eglDestroyContext(egl.display, context);
  } catch (const Error& e) {
    if (why) *why = e.what();
    return false;
  }
  return true;
}

LensRemap MakeLensRemap(const Camera& camera, const RenderOptions& options) {
  options.Check();
  const int s = options.scale_down;
  LensRemap remap;
  remap.output_width = camera.width() / s;
  remap.output_height = camera.height() / s;
  if (remap.output_width < 1 || remap.output_height < 1)
    HB_THROW("Camera '", camera.name(), "' (", camera.width(), "x", camera.height(),
             ") has no pixel left at RenderOptions::scale_down = ", s);
  if (!camera.lens().HasCore())
    HB_THROW("Camera '", camera.name(), "': lens model ", camera.lens().Name(),
             " has no fx, fy, cx, cy core; rendering needs one");
  const int w = remap.output_width, h = remap.output_height;
  const size_t n = static_cast<size_t>(w) * h;

  // Rays of every output pixel's centre (camera pixel coordinates).
  const LensRays lens_rays(camera, options.ray_grid_px);
  std::vector<Eigen::Vector3d> rays(n);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      rays[static_cast<size_t>(v) * w + u] = lens_rays.Ray((u + 0.5) * s - 0.5, (v + 0.5) * s - 0.5);

  // Normalised pinhole coordinates (x/z, y/z) and their extent.
  const double max_tan = std::tan(DegToRad(options.max_half_fov_deg));
  std::vector<float> xn(n), yn(n);
  std::vector<char> valid(n, 0);
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  double worst_deg = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& r = rays[i];
    if (!r.allFinite() || r.z() <= 0) continue;
    const double x = r.x() / r.z(), y = r.y() / r.z();
    const double off_axis = std::hypot(x, y);
    if (off_axis > max_tan) {
      worst_deg = std::max(worst_deg, RadToDeg(std::atan(off_axis)));
      continue;
    }
    valid[i] = 1;
    xn[i] = static_cast<float>(x);
    yn[i] = static_cast<float>(y);
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  }
  if (worst_deg > 0)
    HB_THROW("Camera '", camera.name(), "': its rays reach ", FormatDouble(worst_deg),
             " deg off the optical axis; one pinhole render covers at most "
             "RenderOptions::max_half_fov_deg = ",
             FormatDouble(options.max_half_fov_deg), " deg (allowed up to 85)");
  if (x_hi < x_lo)
    HB_THROW("Camera '", camera.name(), "': no pixel unprojects to a ray in front of it");

  // Source pinhole: the camera's central resolution, shrunk to fit the cap.
  const double fx = std::max(camera.intrinsics()[0], camera.intrinsics()[1]);
  double f = options.oversample * fx / s;
  const double margin = options.margin_px;
  const double span = std::max(x_hi - x_lo, y_hi - y_lo);
  const double room = options.max_source_px - 2 * margin - 8;
  if (f * span > room) f = room / span;
  // Width a multiple of 4 so that glReadPixels rows have no padding.
  auto source_size = [&](double extent) {
    int size = static_cast<int>(std::ceil(f * extent + 2 * margin)) + 2;
    return (size + 3) / 4 * 4;
  };
  remap.source_width = source_size(x_hi - x_lo);
  remap.source_height = source_size(y_hi - y_lo);
  remap.source_f_px = f;
  remap.source_cx_px = (remap.source_width - 1) / 2.0 - f * (x_hi + x_lo) / 2;
  remap.source_cy_px = (remap.source_height - 1) / 2.0 - f * (y_hi + y_lo) / 2;

  remap.map_x.create(h, w, CV_32FC1);
  remap.map_y.create(h, w, CV_32FC1);
  for (int v = 0; v < h; ++v) {
    float* mx = remap.map_x.ptr<float>(v);
    float* my = remap.map_y.ptr<float>(v);
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!valid[i]) {
        mx[u] = my[u] = -16.f;
        continue;
      }
      mx[u] = static_cast<float>(f * xn[i] + remap.source_cx_px);
      my[u] = static_cast<float>(f * yn[i] + remap.source_cy_px);
    }
  }
  return remap;
}

struct Renderer::Impl {
  Rig rig;
  RenderOptions options;
  std::vector<LensRemap> remaps;
  mjModel* model = nullptr;
  mjData* data = nullptr;
  mjvScene scene;
  mjvOption vis_option;
  mjvCamera free_camera;
  mjvPerturb perturb;
  mjrContext context;
  EGLContext egl_context = EGL_NO_CONTEXT;
  bool scene_made = false;
  bool context_made = false;

  ~Impl() {
    if (egl_context != EGL_NO_CONTEXT) {
      eglMakeCurrent(GetEglDisplay().display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context);
      if (context_made) mjr_freeContext(&context);
      eglMakeCurrent(GetEglDisplay().display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(GetEglDisplay().display, egl_context);
    }
    if (scene_made) mjv_freeScene(&scene);
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

Renderer::Renderer(const mjModel* model, const Rig& rig, const RenderOptions& options)
    : impl_(std::make_unique<Impl>()) {
  HB_CHECK(model != nullptr);
  options.Check();
  if (rig.empty()) HB_THROW("Renderer: the rig has no camera");
  Impl& m = *impl_;
  m.rig = rig;
  m.options = options;
  int max_w = 1, max_h = 1;
  for (const Camera& camera : rig.cameras()) {
    m.remaps.push_back(MakeLensRemap(camera, options));
    max_w = std::max(max_w, m.remaps.back().source_width);
    max_h = std::max(max_h, m.remaps.back().source_height);
  }

  m.egl_context = MakeEglContext();
  MakeCurrent(m.egl_context);

  // Our own copy, with an offscreen buffer that fits the largest source view.
  m.model = mj_copyModel(nullptr, model);
  if (!m.model) HB_THROW("Renderer: mj_copyModel failed");
  m.model->vis.global.offwidth = max_w;
  m.model->vis.global.offheight = max_h;
  m.model->vis.quality.offsamples = options.multisamples;
  m.data = mj_makeData(m.model);
  if (!m.data) HB_THROW("Renderer: mj_makeData failed");

  mjv_defaultOption(&m.vis_option);
  if (!options.show_sites)
    for (int g = 0; g < mjNGROUP; ++g) m.vis_option.sitegroup[g] = 0;
  mjv_defaultCamera(&m.free_camera);
  mjv_defaultPerturb(&m.perturb);
  mjv_defaultScene(&m.scene);
  mjv_makeScene(m.model, &m.scene, 2000 + 2 * m.model->ngeom + m.model->nsite);
  m.scene_made = true;
  mjr_defaultContext(&m.context);
  mjr_makeContext(m.model, &m.context, mjFONTSCALE_100);
  m.context_made = true;
  if (m.context.offWidth < max_w || m.context.offHeight < max_h)
    HB_THROW("Renderer: MuJoCo's offscreen buffer is ", m.context.offWidth, "x",
             m.context.offHeight, ", smaller than the ", max_w, "x", max_h,
             " source view (lower RenderOptions::max_source_px or oversample)");
}

Renderer::~Renderer() = default;

const LensRemap& Renderer::remap(size_t camera_index) const {
  if (camera_index >= impl_->remaps.size())
    HB_THROW("Renderer: camera index ", camera_index, " out of range; the rig has ",
             impl_->remaps.size(), " cameras");
  return impl_->remaps[camera_index];
}

const Rig& Renderer::rig() const { return impl_->rig; }

cv::Mat Renderer::Render(const std::vector<double>& qpos, size_t camera_index) {
  Impl& m = *impl_;
  const LensRemap& lens = remap(camera_index);
  if (static_cast<int>(qpos.size()) != m.model->nq)
    HB_THROW("Renderer: qpos has ", qpos.size(), " numbers, the model has nq = ",
             m.model->nq);
  for (double x : qpos)
    if (!std::isfinite(x)) HB_THROW("Renderer: qpos has a non-finite value");
  MakeCurrent(m.egl_context);

  std::copy(qpos.begin(), qpos.end(), m.data->qpos);
  // Positions of bodies, geoms, sites, cameras, lights and tendons: what
  // mjv_updateScene reads (no dynamics, so no inertia warnings).
  mj_kinematics(m.model, m.data);
  mj_comPos(m.model, m.data);
  mj_camlight(m.model, m.data);
  mj_tendon(m.model, m.data);
  mjv_updateScene(m.model, m.data, &m.vis_option, &m.perturb, &m.free_camera, mjCAT_ALL,
                  &m.scene);

  // Our camera (x right, y down, z forward) as OpenGL's eye: forward = +z,
  // up = -y; frustum of the source pinhole at the near plane n (see
  // docs/synthetic.md "Renders" for the derivation).
  const Camera& camera = m.rig[camera_index];
  const Eigen::Matrix3d world_from_cam = camera.cam_from_world().R().transpose();
  const Eigen::Vector3d pos = camera.CenterInWorld();
  const Eigen::Vector3d forward = world_from_cam.col(2);
  const Eigen::Vector3d up = -world_from_cam.col(1);
  const double n = m.options.near_m, f = lens.source_f_px;
  const double w = lens.source_width, h = lens.source_height;
  for (int c = 0; c < 2; ++c) {
    mjvGLCamera& gl = m.scene.camera[c];
    for (int k = 0; k < 3; ++k) {
      gl.pos[k] = static_cast<float>(pos[k]);
      gl.forward[k] = static_cast<float>(forward[k]);
      gl.up[k] = static_cast<float>(up[k]);
    }
    gl.frustum_near = static_cast<float>(n);
    gl.frustum_far = static_cast<float>(m.options.far_m);
    gl.frustum_center = static_cast<float>(n * ((w - 1) / 2 - lens.source_cx_px) / f);
    gl.frustum_bottom = static_cast<float>(n * (lens.source_cy_px - h + 0.5) / f);
    gl.frustum_top = static_cast<float>(n * (lens.source_cy_px + 0.5) / f);
  }
  // The headlight was placed at the free camera by mjv_updateScene.
  for (int i = 0; i < m.scene.nlight; ++i) {
    mjvLight& light = m.scene.lights[i];
    if (!light.headlight) continue;
    for (int k = 0; k < 3; ++k) {
      light.pos[k] = static_cast<float>(pos[k]);
      light.dir[k] = static_cast<float>(forward[k]);
    }
  }

  mjr_setBuffer(mjFB_OFFSCREEN, &m.context);
  const mjrRect viewport = {0, 0, lens.source_width, lens.source_height};
  mjr_render(viewport, &m.scene, &m.context);
  cv::Mat rgb(lens.source_height, lens.source_width, CV_8UC3);
  mjr_readPixels(rgb.data, nullptr, viewport, &m.context);

  // OpenGL rows run bottom-up.
  cv::Mat bgr;
  cv::flip(rgb, rgb, 0);
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::Mat out;
  cv::remap(bgr, out, lens.map_x, lens.map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0, 0, 0));
  return out;
}

RenderTrialSummary RenderTrial(const mjModel* model,
                               const std::vector<std::vector<double>>& qpos_per_frame,
                               const Rig& rig, const std::string& output_dir,
                               const RenderOptions& options) {
  HB_CHECK(model != nullptr);
  const auto start = std::chrono::steady_clock::now();
  options.Check();
  for (size_t t = 0; t < qpos_per_frame.size(); ++t)
    if (static_cast<int>(qpos_per_frame[t].size()) != model->nq)
      HB_THROW("RenderTrial: frame ", t, ": qpos has ", qpos_per_frame[t].size(),
               " numbers, the model has nq = ", model->nq);
  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  if (ec) HB_THROW("RenderTrial: cannot create directory '", output_dir, "': ", ec.message());

  Renderer renderer(model, rig, options);
  RenderTrialSummary summary;
  const std::string& cc = options.video_fourcc;
  const int fourcc = cv::VideoWriter::fourcc(cc[0], cc[1], cc[2], cc[3]);
  for (size_t c = 0; c < rig.size(); ++c) {
    const std::string name = SafeFileName(rig[c].name());
    const LensRemap& lens = renderer.remap(c);
    const std::string frame_dir = output_dir + "/" + name;
    if (options.write_png) {
      std::filesystem::create_directories(frame_dir, ec);
      if (ec) HB_THROW("RenderTrial: cannot create directory '", frame_dir, "': ", ec.message());
    }
    cv::VideoWriter video;
    const std::string video_path = output_dir + "/" + name + ".avi";
    if (options.write_video) {
      video.open(video_path, fourcc, options.video_fps_hz,
                 cv::Size(lens.output_width, lens.output_height), true);
      if (!video.isOpened())
        HB_THROW("RenderTrial: OpenCV cannot write video '", video_path, "' with fourcc '",
                 cc, "' (RenderOptions::video_fourcc; MJPG in .avi works with Debian's OpenCV)");
    }
    int frames = 0;
    for (size_t t = 0; t < qpos_per_frame.size();
         t += static_cast<size_t>(options.every_nth_frame)) {
      const cv::Mat image = renderer.Render(qpos_per_frame[t], c);
      if (options.write_png) {
        char file[32];
        std::snprintf(file, sizeof file, "/frame_%06zu.png", t);
        const std::string path = frame_dir + file;
        if (!cv::imwrite(path, image)) HB_THROW("RenderTrial: cannot write '", path, "'");
        summary.png_files.push_back(path);
      }
      if (options.write_video) video.write(image);
      ++frames;
    }
    if (options.write_video) {
      video.release();
      summary.video_files.push_back(video_path);
    }
    summary.frames_rendered = frames;
  }
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

RenderTrialSummary RenderTrial(const std::string& model_path,
                               const std::vector<std::vector<double>>& qpos_per_frame,
                               const Rig& rig, const std::string& output_dir,
                               const RenderOptions& options) {
  mjModel* model = LoadMjcfFile(model_path, "RenderTrial: cannot load model");
  std::unique_ptr<mjModel, void (*)(mjModel*)> owned(model, mj_deleteModel);
  return RenderTrial(model, qpos_per_frame, rig, output_dir, options);
}

}  // namespace hb
