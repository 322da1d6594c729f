#include "render/ir_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "render/ray_scene.hpp"

namespace semtwin::render {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Blender takes the rig's millimetres for metres, so its lights' inverse-square falloff is in
// scene units: the rig scales each light's power by 1e6 (rig.py, LIGHT_POWER_SCALE) so that a
// light's watts mean what they would at metre scale, and so does this renderer.
constexpr double kLightPowerScale = 1e6;
constexpr int kMaxGroups = 6;  // faces shaded apart within one pixel
constexpr double kBounceReachMm = 50.0;  // how far a bounce ray looks for what lights it

double blackman_harris(double x, double width) {
  const double v = 2 * kPi * (x / width + 0.5);
  return 0.35875 - 0.48829 * std::cos(v) + 0.14128 * std::cos(2 * v) - 0.01168 * std::cos(3 * v);
}

double srgb_encode(double linear) {
  linear = std::clamp(linear, 0.0, 1.0);
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055;
}

// A light in the camera frame.
struct PlacedLight {
  LightType type;
  Eigen::Vector3d position, emit_axis;  // emit_axis: the light's +z, the way it shines
  Eigen::Vector3d u, v;                 // the light's x and y axes (an area light's extent)
  double power, size;
};

// A surface's reflectance as the twin's Principled BSDF has it, reduced to grey: a diffuse lobe
// and a GGX lobe (Smith shadowing, Schlick Fresnel, specular 0.5: F0 = 0.04 for dielectrics).
struct Surface {
  double albedo = 0.8, metallic = 0, alpha = 0.25;

  double brdf(const Eigen::Vector3d& n, const Eigen::Vector3d& to_view, const Eigen::Vector3d& to_light) const {
    const double nl = n.dot(to_light), nv = std::max(n.dot(to_view), 1e-4);
    const Eigen::Vector3d h = (to_light + to_view).normalized();
    const double nh = std::max(n.dot(h), 0.0), vh = std::max(to_view.dot(h), 0.0), a2 = alpha * alpha;
    const double dd = nh * nh * (a2 - 1) + 1;
    const double D = a2 / (kPi * dd * dd);
    auto g1 = [&](double x) { return 2 * x / (x + std::sqrt(a2 + (1 - a2) * x * x)); };
    const double f0 = 0.04 * (1 - metallic) + albedo * metallic;
    const double F = f0 + (1 - f0) * std::pow(1 - vh, 5);
    return albedo * (1 - metallic) / kPi + D * g1(nl) * g1(nv) * F / (4 * nl * nv);
  }
};

struct Shader {
  const Setup& setup;
  const std::vector<RayScene>& shadow_scenes;  // one per light, culled to its corridor
  const std::vector<PlacedLight>& lights;
  int light_samples;

  Surface surface_of(const RayHit& hit) const {
    Surface s;
    if (hit.material >= 0) {
      const Material& m = setup.materials[hit.material];
      s.albedo = 0.299 * m.color.x() + 0.587 * m.color.y() + 0.114 * m.color.z();
      s.metallic = m.metallic;
      s.alpha = std::max(m.roughness * m.roughness, 1e-3);
    }
    return s;
  }

  const RayScene* bounce_scene = nullptr;      // what light bounces off (near the seen points)
  int bounce_strata = 0;                       // per axis of the cosine-weighted hemisphere
  double bounce_gain = 1;

  // Radiance from a surface point towards the camera (at the origin): direct light from
  // light_samples^2 points of each light, and light that bounced once off what surrounds it (the
  // white cubes light the black plate beside them), diffusely.
  // The bounce's strata are shifted by (shift_u, shift_v) in [0, 1)^2, a different shift at each
  // shading point (Cranley-Patterson rotation): one pattern for all would catch a neighbour's light
  // in steps that follow the geometry, a banded shading whose bands move with the pose and which
  // the alignment then reads as the marker's edges moving (tens of um of depth); shifted, the
  // error is a noise that the pixels average away.
  double radiance(const RayHit& hit, double shift_u = 0.5, double shift_v = 0.5) const {
    double total = direct(hit, (-hit.point).normalized(), light_samples);
    const Surface surface = surface_of(hit);
    if (bounce_scene && bounce_strata > 0 && surface.metallic < 1) {
      const Eigen::Vector3d& n = hit.normal;
      const Eigen::Vector3d t = n.unitOrthogonal(), b = n.cross(t);
      const int nb = bounce_strata;
      double sum = 0;
      for (int j = 0; j < nb; ++j)
        for (int i = 0; i < nb; ++i) {
          const double u = (i + shift_u) / nb, v = (j + shift_v) / nb, r = std::sqrt(u), phi = 2 * kPi * v;
          const Eigen::Vector3d w = r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0, 1 - u)) * n;
          const auto h = bounce_scene->first_hit(hit.point + 1e-6 * n, w, kBounceReachMm, 1e-6);
          if (h) sum += direct(*h, -w, 1);
        }
      total += bounce_gain * surface.albedo * (1 - surface.metallic) * sum / (nb * nb);
    }
    return total;
  }

  double direct(const RayHit& hit, const Eigen::Vector3d& to_view, int light_samples) const {
    const Surface surface = surface_of(hit);
    const Eigen::Vector3d& n = hit.normal;
    const Eigen::Vector3d p = hit.point + 1e-6 * n;
    const int count = light_samples * light_samples;
    double total = 0;
    for (std::size_t li = 0; li < lights.size(); ++li) {
      const PlacedLight& light = lights[li];
      Eigen::Vector3d du = light.u, dv = light.v;
      if (light.type != LightType::Area) {
        // A point light's samples lie on the disc facing the point (Cycles' sphere light, radius size/2).
        const Eigen::Vector3d w = (light.position - p).normalized();
        du = w.unitOrthogonal();
        dv = w.cross(du);
      }
      double sum = 0;
      for (int s = 0; s < count; ++s) {
        double a = ((s % light_samples) + 0.5) / light_samples - 0.5;
        double b = ((s / light_samples) + 0.5) / light_samples - 0.5;
        if (light.type != LightType::Area) {
          // Square -> disc, keeping the samples stratified (concentric mapping).
          const double r = std::max(std::abs(a), std::abs(b));
          const double phi = r == 0 ? 0
                             : std::abs(a) >= std::abs(b) ? (kPi / 4) * (b / a) + (a < 0 ? kPi : 0)
                                                          : kPi / 2 - (kPi / 4) * (a / b) + (b < 0 ? kPi : 0);
          a = r * std::cos(phi);
          b = r * std::sin(phi);
        }
        const Eigen::Vector3d q = light.position + (a * light.size) * du + (b * light.size) * dv;
        Eigen::Vector3d d = q - p;
        const double dist = d.norm();
        d /= dist;
        const double cos_r = n.dot(d);
        if (cos_r <= 0) continue;
        double cos_l = 1;
        if (light.type == LightType::Area) {
          cos_l = light.emit_axis.dot(-d);  // a point behind the light's face gets nothing
          if (cos_l <= 0) continue;
        }
        if (shadow_scenes[li].blocked(p, d, dist - 1e-6, 1e-6)) continue;
        sum += surface.brdf(n, to_view, d) * cos_r * cos_l / (dist * dist);
      }
      sum /= count;
      // Area: a Lambertian emitter of radiance P / (pi A). Point: intensity P / (4 pi).
      total += light.type == LightType::Area ? light.power * sum / kPi : light.power * sum / (4 * kPi);
    }
    return total;
  }
};

double distance_to_segment(const Eigen::Vector3d& c, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((c - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
  return (a + t * ab - c).norm();
}

// Each light in the camera frame at configuration q.
std::vector<PlacedLight> placed_lights(const Setup& setup, const KinematicTree& tree,
                                       const Eigen::Isometry3d& camera_from_chamber, const Configuration& q) {
  std::vector<PlacedLight> lights;
  for (const Light& l : setup.lights) {
    const Eigen::Isometry3d camera_from_light = camera_from_chamber * tree.chamber_from_body(l.body, q) * l.body_from_light;
    PlacedLight p;
    p.type = l.type;
    p.position = camera_from_light.translation();
    p.u = camera_from_light.linear().col(0);
    p.v = camera_from_light.linear().col(1);
    p.emit_axis = camera_from_light.linear().col(2);
    p.power = l.power_w * kLightPowerScale * (0.299 * l.color.x() + 0.587 * l.color.y() + 0.114 * l.color.z());
    p.size = l.size_mm;
    lights.push_back(p);
  }
  return lights;
}

// Rays through pixels (z = 1: the camera's clip is on z) and the first solid each meets.
struct PixelRays {
  const geometry::Camera& camera;
  double near, far;

  Eigen::Vector3d operator()(double px, double py) const {
    const Eigen::Vector2d nrm = camera.undistort(camera.normalised({px, py}));
    return Eigen::Vector3d(nrm.x(), nrm.y(), 1.0);
  }
  std::optional<RayHit> first_hit(const RayScene& scene, const Eigen::Vector3d& r) const {
    const double scale = r.norm();
    return scene.first_hit(Eigen::Vector3d::Zero(), r / scale, far * scale, near * scale);
  }
};

// The scene culled for one region: what primary rays can meet (the box's frustum grown by the
// filter's reach), each light's shadow corridor and what bounces light onto the seen points.
struct CulledScenes {
  RayScene primary;
  std::vector<RayScene> shadows;  // one per light
  RayScene bounce;
};

// What rays through the pixel box [x0, x1) x [y0, y1) can meet: the solids whose bounding spheres
// reach into its frustum (the four corner rays' planes). Exact for a pinhole; `grow_px` covers a
// lens's curvature of the box's sides.
RayScene frustum_scene(const RayScene& scene, const PixelRays& ray, double x0, double y0, double x1, double y1,
                       double grow_px) {
  const Eigen::Vector3d corner[4] = {ray(x0 - grow_px, y0 - grow_px), ray(x1 + grow_px, y0 - grow_px),
                                     ray(x1 + grow_px, y1 + grow_px), ray(x0 - grow_px, y1 + grow_px)};
  Eigen::Vector3d side[4];
  for (int k = 0; k < 4; ++k) side[k] = corner[k].cross(corner[(k + 1) % 4]).normalized();
  const double inward = side[0].dot(corner[2]) > 0 ? 1 : -1;
  return scene.restricted([&](const Eigen::Vector3d& c, double radius) {
    for (const Eigen::Vector3d& s : side)
      if (inward * s.dot(c) < -radius) return false;
    return true;
  });
}

CulledScenes cull_scenes(const RayScene& full_scene, const PixelBox& region, double reach,
                         const std::vector<PlacedLight>& lights, const PixelRays& ray) {
  RayScene primary = frustum_scene(full_scene, ray, region.x0, region.y0, region.x1, region.y1, reach);
  // Shadow rays run from what the box shows to each light: a corridor around the segments from
  // the visible points' bounding sphere (found on a coarse grid of pixel centres) to the light.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (int y = region.y0; y < region.y1 + 3; y += 4)
    for (int x = region.x0; x < region.x1 + 3; x += 4) {
      const Eigen::Vector3d r = ray(std::min(x, region.x1 - 1), std::min(y, region.y1 - 1));
      const auto hit = primary.first_hit(Eigen::Vector3d::Zero(), r.normalized(), ray.far * r.norm(), ray.near * r.norm());
      if (hit) lo = lo.cwiseMin(hit->point), hi = hi.cwiseMax(hit->point);
    }
  const Eigen::Vector3d seen_centre = (lo + hi) / 2;
  const double seen_radius = (hi - lo).allFinite() && (hi.array() >= lo.array()).all() ? (hi - lo).norm() / 2 + 2.0 : 0.0;
  std::vector<RayScene> shadows;
  for (const PlacedLight& l : lights)
    shadows.push_back(full_scene
                          .restricted([&](const Eigen::Vector3d& c, double radius) {
                            return seen_radius > 0 &&
                                   distance_to_segment(c, seen_centre, l.position) < radius + seen_radius + l.size;
                          })
                          // A shadow ray's every point lies this near the seen points' centre (it
                          // starts at a seen point or where a bounce ray from one ended).
                          .within(seen_centre, std::max(seen_radius + kBounceReachMm,
                                                        (l.position - seen_centre).norm() + l.size)));
  // Light bounces off what lies near the seen points.
  // (Bounce rays end within kBounceReachMm: solids further from every seen point cannot be met.)
  RayScene bounce = full_scene
                        .restricted([&](const Eigen::Vector3d& c, double radius) {
                          return seen_radius > 0 && (c - seen_centre).norm() < radius + seen_radius + 5.0;
                        })
                        .within(seen_centre, seen_radius + kBounceReachMm);
  return CulledScenes{std::move(primary), std::move(shadows), std::move(bounce)};
}

// In [0, 1), from a hash of a sample's cell: the same render every time, and no regular grid's
// aliasing along the edges.
double hash_unit(std::uint32_t a, std::uint32_t b) {
  std::uint32_t v = a * 0x9E3779B1u ^ (b + 0x7F4A7C15u) * 0x85EBCA77u;
  v ^= v >> 15, v *= 0x2C1B3C6Du, v ^= v >> 12, v *= 0x297A2D39u, v ^= v >> 15;
  return (v & 0xFFFFFF) / 16777216.0;
}

// The radiance on a grid n times finer than the pixels, over the region grown by the filter's reach.
struct RadianceGrid {
  int n, reach_px, sx0, sx1, sy0, sy1, fw, fh;
  std::vector<float> values;

  RadianceGrid(const PixelBox& region, const IrRenderOptions& o, int w, int h)
      : n(o.pixel_samples), reach_px(static_cast<int>(std::ceil(o.filter_width_px / 2))),
        sx0(std::max(0, region.x0 - reach_px)), sx1(std::min(w, region.x1 + reach_px)),
        sy0(std::max(0, region.y0 - reach_px)), sy1(std::min(h, region.y1 + reach_px)),
        fw((sx1 - sx0) * n), fh((sy1 - sy0) * n), values(static_cast<std::size_t>(fw) * fh, 0.0f) {}
};

// One pixel's cells of the grid, each sample jittered inside its cell. A pixel's samples on one
// face share one shading, with every light sample: shading varies slowly across a pixel, while
// which face a sample sees is what makes the edges.
void sample_pixel(RadianceGrid& grid, int x, int y, const RayScene& scene, const Shader& shader, const PixelRays& ray,
                  const IrRenderOptions& options) {
  struct Shaded {
    int body, material;
    Eigen::Vector3d normal;
    double radiance;
  };
  const int n = grid.n;
  Shaded shaded[kMaxGroups];
  int groups = 0;
  // m x m jittered samples a cell: one on a single face; an edge pixel's (more than one
  // face among its first samples) are taken again m = edge_samples times finer.
  for (int pass = 0; pass < 2; ++pass) {
    const int m = pass == 0 ? 1 : options.edge_samples;
    if (pass == 1 && (groups <= 1 || m <= 1)) break;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const int fx = (x - grid.sx0) * n + i, fy = (y - grid.sy0) * n + j;
        double sum = 0;
        for (int b = 0; b < m; ++b)
          for (int a = 0; a < m; ++a) {
            const std::uint32_t key = static_cast<std::uint32_t>(fx * m + a), row = static_cast<std::uint32_t>(fy * m + b);
            const double px = x - 0.5 + (i + (a + hash_unit(key, 2 * row + 4 * pass)) / m) / n;
            const double py = y - 0.5 + (j + (b + hash_unit(key, 2 * row + 1 + 4 * pass)) / m) / n;
            const auto hit = ray.first_hit(scene, ray(px, py));
            if (!hit) continue;
            int g = 0;
            while (g < groups && !(shaded[g].body == hit->body && shaded[g].material == hit->material &&
                                   shaded[g].normal.dot(hit->normal) > 0.999))
              ++g;
            if (g == groups) {
              if (groups == kMaxGroups) g = groups - 1;  // more faces than that in one pixel: share the last
              else {
                // The bounce's shift from a hash of the pixel and the face: the same render every
                // time, and a region's pixels as the full frame's.
                double su = 0.5, sv = 0.5;
                if (options.bounce_rotation) {
                  const std::uint32_t px_key = static_cast<std::uint32_t>(x), py_key = static_cast<std::uint32_t>(y);
                  su = hash_unit(px_key, 2 * py_key + 8 * (groups + 1) + 1000003u);
                  sv = hash_unit(px_key, 2 * py_key + 1 + 8 * (groups + 1) + 1000003u);
                }
                shaded[groups++] = {hit->body, hit->material, hit->normal, shader.radiance(*hit, su, sv)};
              }
            }
            sum += shaded[g].radiance;
          }
        grid.values[static_cast<std::size_t>(fy) * grid.fw + fx] = static_cast<float>(sum / (m * m));
      }
  }
}

// Rows [y_begin, y_end) of the grid, tile by tile: a tile's rays test only the solids in its own
// frustum (a marker's cube spans a few tiles; the region's frustum holds all of them).
void sample_radiance(RadianceGrid& grid, int y_begin, int y_end, const RayScene& scene, const Shader& shader,
                     const PixelRays& ray, const IrRenderOptions& options) {
  constexpr int kTile = 16;
  for (int ty = y_begin; ty < y_end; ty += kTile)
    for (int tx = grid.sx0; tx < grid.sx1; tx += kTile) {
      const int ty1 = std::min(ty + kTile, y_end), tx1 = std::min(tx + kTile, grid.sx1);
      // Samples lie within half a pixel of their pixel's centre.
      const RayScene tile = frustum_scene(scene, ray, tx - 0.5, ty - 0.5, tx1 - 0.5, ty1 - 0.5, 2.0);
      for (int y = ty; y < ty1; ++y)
        for (int x = tx; x < tx1; ++x) sample_pixel(grid, x, y, tile, shader, ray, options);
    }
}

// The Blackman-Harris filter over its full width, separable: each grid cell's offset from a
// pixel's first cell and its normalised weight.
struct FilterTap {
  int offset;
  double weight;
};

std::vector<FilterTap> filter_taps(double width_px, int n, int reach_px) {
  std::vector<FilterTap> taps;
  double sum = 0;
  for (int k = -reach_px * n - n; k <= reach_px * n + n; ++k) {
    const double d = (k + 0.5) / n - 0.5;  // sample cell k's centre, from the pixel's centre
    if (std::abs(d) >= width_px / 2) continue;
    taps.push_back({k, blackman_harris(d, width_px)});
    sum += taps.back().weight;
  }
  for (FilterTap& t : taps) t.weight /= sum;
  return taps;
}

// Rows [y_begin, y_end) of the region's pixels: the grid filtered and decimated, sRGB-encoded, and
// whether the pixel's centre sees the marker.
void filter_to_pixels(const RadianceGrid& grid, const std::vector<FilterTap>& taps, int y_begin, int y_end,
                      const PixelBox& region, const RayScene& scene, const PixelRays& ray, int marker_body, IrRender& out) {
  const int w = out.image.width();
  for (int y = y_begin; y < y_end; ++y)
    for (int x = region.x0; x < region.x1; ++x) {
      double value = 0, weight = 0;
      for (const FilterTap& ty : taps) {
        const int fy = (y - grid.sy0) * grid.n + ty.offset;
        if (fy < 0 || fy >= grid.fh) continue;
        for (const FilterTap& tx : taps) {
          const int fx = (x - grid.sx0) * grid.n + tx.offset;
          if (fx < 0 || fx >= grid.fw) continue;
          value += ty.weight * tx.weight * grid.values[static_cast<std::size_t>(fy) * grid.fw + fx];
          weight += ty.weight * tx.weight;
        }
      }
      out.image.at(x, y) = static_cast<float>(255.0 * srgb_encode(weight > 0 ? value / weight : 0));
      const Eigen::Vector3d r = ray(x, y);
      const auto centre = scene.first_hit(Eigen::Vector3d::Zero(), r.normalized(), ray.far * r.norm(), ray.near * r.norm());
      out.marker_mask[static_cast<std::size_t>(y) * w + x] = centre && centre->body == marker_body;
    }
}

}  // namespace


IrRenderer::IrRenderer(const Setup& setup, const IrRenderOptions& options)
    : setup_(setup), tree_(setup), options_(options) {
  if (options.pixel_samples < 1 || options.pixel_samples > 16 || options.light_samples < 1 ||
      options.light_samples > 16 || !(options.filter_width_px > 0 && options.filter_width_px < 8) || options.threads < 1 ||
      options.bounce_samples < 0 || options.bounce_samples > 16 ||
      !(options.marker_margin_px >= 0))
    throw InvalidInput("IrRenderer: options out of range (pixel_samples and light_samples 1-16, "
                       "filter width 0-8 px, threads >= 1)");
  const Camera& c = setup.camera;
  geometry::Distortion d{c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.distortion[4]};
  camera_ = geometry::Camera::from_matrix(c.K(), d);
  for (std::size_t b = 0; b < setup.bodies.size(); ++b)
    if (setup.bodies[b].name == setup.marker.body) marker_body_ = static_cast<int>(b);
}

std::optional<PixelBox> IrRenderer::marker_box(const Configuration& q, double margin_px) const {
  const Eigen::Isometry3d camera_from_marker = tree_.camera_from_frame("marker", q);
  const Marker& m = setup_.marker;
  double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
  for (double x : {-m.plate.x() / 2, m.plate.x() / 2})
    for (double y : {-m.plate.y() / 2, m.plate.y() / 2})
      for (double z : {-m.plate.z(), m.cube_size}) {
        const Eigen::Vector3d c = camera_from_marker * Eigen::Vector3d(x, y, z);
        if (c.z() <= 0) return std::nullopt;
        const Eigen::Vector2d px = camera_.pixel(camera_.distort({c.x() / c.z(), c.y() / c.z()}));
        lo_x = std::min(lo_x, px.x()), hi_x = std::max(hi_x, px.x());
        lo_y = std::min(lo_y, px.y()), hi_y = std::max(hi_y, px.y());
      }
  const int w = setup_.camera.width, h = setup_.camera.height;
  PixelBox box;
  box.x0 = std::clamp(static_cast<int>(std::floor(lo_x - margin_px)), 0, w);
  box.y0 = std::clamp(static_cast<int>(std::floor(lo_y - margin_px)), 0, h);
  box.x1 = std::clamp(static_cast<int>(std::ceil(hi_x + margin_px)) + 1, 0, w);
  box.y1 = std::clamp(static_cast<int>(std::ceil(hi_y + margin_px)) + 1, 0, h);
  if (box.x1 <= box.x0 || box.y1 <= box.y0) return std::nullopt;
  return box;
}

IrRender IrRenderer::render_marker_box(const Configuration& q) const {
  const auto box = marker_box(tree_.validated(q), options_.marker_margin_px);
  if (!box) throw InvalidInput("IrRenderer: the marker is not in front of the camera at this configuration");
  return render(q, *box);
}

IrRender IrRenderer::render(const Configuration& q_in, const PixelBox& region) const {
  const Configuration q = tree_.validated(q_in);
  const int w = setup_.camera.width, h = setup_.camera.height;
  if (region.x0 < 0 || region.y0 < 0 || region.x1 > w || region.y1 > h || region.x1 <= region.x0 ||
      region.y1 <= region.y0)
    throw InvalidInput("IrRenderer: the region must be a non-empty box inside the " + std::to_string(w) + "x" +
                       std::to_string(h) + " frame");
  const Eigen::Isometry3d camera_from_chamber = tree_.chamber_from_camera(q).inverse();
  std::vector<Eigen::Isometry3d> camera_from_bodies;
  for (const Body& b : setup_.bodies) camera_from_bodies.push_back(camera_from_chamber * tree_.chamber_from_body(b.name, q));
  const RayScene full_scene(setup_, camera_from_bodies);
  const std::vector<PlacedLight> lights = placed_lights(setup_, tree_, camera_from_chamber, q);
  const PixelRays rays{camera_, setup_.camera.clip_start_mm, setup_.camera.clip_end_mm};
  const CulledScenes scenes = cull_scenes(full_scene, region, options_.filter_width_px, lights, rays);
  Shader shader{setup_, scenes.shadows, lights, options_.light_samples};
  shader.bounce_scene = &scenes.bounce;
  shader.bounce_strata = options_.bounce_samples;
  shader.bounce_gain = options_.bounce_gain;

  RadianceGrid grid(region, options_, w, h);
  parallel_for(grid.sy1 - grid.sy0, options_.threads, [&](int begin, int end) {
    sample_radiance(grid, grid.sy0 + begin, grid.sy0 + end, scenes.primary, shader, rays, options_);
  });
  IrRender out;
  out.image = GrayImage(w, h, 0.0f);
  out.marker_mask.assign(static_cast<std::size_t>(w) * h, 0);
  out.region = region;
  const std::vector<FilterTap> taps = filter_taps(options_.filter_width_px, grid.n, grid.reach_px);
  parallel_for(region.y1 - region.y0, options_.threads, [&](int begin, int end) {
    filter_to_pixels(grid, taps, region.y0 + begin, region.y0 + end, region, scenes.primary, rays, marker_body_, out);
  });
  return out;
}

}  // namespace semtwin::render
