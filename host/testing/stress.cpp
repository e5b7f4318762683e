#include "host/testing/stress.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <fstream>
#include <sstream>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include "host/common/timing.h"
#include "host/opencl/shade_pixels_launch.h"
#include "host/common/errors.h"

namespace clshade::stress {
namespace {

using glm::dvec3;
using glm::dvec4;

constexpr double kFloatUlpAtOne = 1.1920928955078125e-7; // 2^-23

// A small, portable generator (splitmix64): the same stream on every platform and
// standard library, unlike std:: distributions.
class Random {
public:
    explicit Random(uint64_t seed) : state_(seed) {}
    uint64_t next()
    {
        uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; } // [0, 1)
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
    int below(int n) { return static_cast<int>(next() % static_cast<uint64_t>(n)); }
    double sign() { return (next() & 1) ? 1.0 : -1.0; }
    dvec3 unit()
    {
        for (;;) {
            dvec3 v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
            double l2 = glm::dot(v, v);
            if (l2 > 1e-4 && l2 <= 1)
                return v / std::sqrt(l2);
        }
    }
    // A direction within `half_angle` radians of -Z: a point the camera sees.
    dvec3 in_view(double half_angle = 0.6)
    {
        double t = std::tan(half_angle);
        return glm::normalize(dvec3(uniform(-t, t), uniform(-t, t), -1));
    }

private:
    uint64_t state_;
};

// Any unit vector perpendicular to n (unit).
dvec3 perpendicular(const dvec3& n)
{
    dvec3 a = std::fabs(n.x) < 0.6 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
    return glm::normalize(glm::cross(n, a));
}

// v rotated by `angle` towards the unit direction t (t perpendicular to v, both unit).
dvec3 tilt(const dvec3& v, const dvec3& t, double angle)
{
    return std::cos(angle) * v + std::sin(angle) * t;
}

void store4(float* out, const dvec4& v)
{
    for (int i = 0; i < 4; ++i)
        out[i] = static_cast<float>(v[i]);
}

ClsLight point_light(const dvec3& position, const dvec3& attenuation = dvec3(1, 0, 0),
                     const dvec4& diffuse = dvec4(1), const dvec4& specular = dvec4(1))
{
    ClsLight l{};
    store4(l.position, dvec4(position, 1));
    store4(l.diffuse, diffuse);
    store4(l.specular, specular);
    store4(l.attenuation, dvec4(attenuation, std::numeric_limits<double>::infinity()));
    return l;
}

ClsLight directional_light(const dvec3& towards, const dvec4& diffuse = dvec4(1),
                           const dvec4& specular = dvec4(1))
{
    ClsLight l{};
    store4(l.position, dvec4(glm::normalize(towards), 0));
    store4(l.diffuse, diffuse);
    store4(l.specular, specular);
    store4(l.attenuation, dvec4(1, 0, 0, std::numeric_limits<double>::infinity()));
    return l;
}

ClsMaterial material(const dvec4& ke, const dvec4& ka, const dvec4& kd, const dvec4& ks,
                     double shininess)
{
    ClsMaterial m{};
    store4(m.ke, ke);
    store4(m.ka, ka);
    store4(m.kd, kd);
    store4(m.ks, ks);
    m.shininess = static_cast<float>(shininess);
    return m;
}

dvec4 random_colour(Random& rng, double lo = 0, double hi = 1)
{
    return dvec4(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
}

// The classic material of order-1 colours with the given shininess.
ClsMaterial ordinary_material(Random& rng, double shininess)
{
    return material(random_colour(rng, 0, 0.2), random_colour(rng, 0, 0.5), random_colour(rng),
                    random_colour(rng), shininess);
}

// Builds a case's frame: ambient sum of order 0.1, background a colour no shaded pixel
// is likely to have, eye at the origin.
ShadingInputs make_inputs(std::vector<ClsLight> lights, std::vector<ClsMaterial> materials,
                          const dvec4& ambient = dvec4(0.1, 0.1, 0.1, 0.1))
{
    ShadingInputs in;
    in.lights = std::move(lights);
    in.materials = std::move(materials);
    store4(in.frame.ambient_sum, ambient);
    store4(in.frame.background, dvec4(0.25, 0.5, 0.75, 1));
    in.frame.light_count = static_cast<uint32_t>(in.lights.size());
    in.frame.material_count = static_cast<uint32_t>(in.materials.size());
    return in;
}

dvec3 light_position(const ClsLight& l) { return dvec3(l.position[0], l.position[1], l.position[2]); }

// A case under construction: allocates the G-buffer and sets pixels one by one.
struct Builder {
    StressCase c;
    size_t next = 0;

    Builder(std::string name, std::string description, size_t samples, ShadingInputs inputs, Bound bound)
    {
        c.name = std::move(name);
        c.description = std::move(description);
        c.samples = samples;
        c.inputs = std::move(inputs);
        c.bound = bound;
        const int width = static_cast<int>(std::min<size_t>(samples, 1024));
        const int height = static_cast<int>((samples + width - 1) / width);
        c.gbuffer.allocate(std::max(width, 1), std::max(height, 1), false, ~size_t(0));
    }

    // Sets the next pixel; p and n are rounded to float here.
    void add(const dvec3& p, const dvec3& n, uint32_t material)
    {
        add_float(static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z),
                  static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z), material);
    }

    void add_float(float px, float py, float pz, float nx, float ny, float nz, uint32_t material)
    {
        CLS_CHECK_OP(next, <, c.samples);
        GBuffer& g = c.gbuffer;
        const int x = static_cast<int>(next % g.width), y = static_cast<int>(next / g.width);
        const size_t i = g.index(x, y);
        g.px[i] = px, g.py[i] = py, g.pz[i] = pz;
        g.nx[i] = nx, g.ny[i] = ny, g.nz[i] = nz;
        g.material[i] = material;
        if (!(std::isfinite(px) && std::isfinite(py) && std::isfinite(pz) && std::isfinite(nx) &&
              std::isfinite(ny) && std::isfinite(nz)))
            ++c.non_finite_inputs;
        ++next;
    }

    StressCase finish()
    {
        CLS_CHECK_OP(next, ==, c.samples);
        return std::move(c);
    }
};

// The normal at which the mirror reflection of the eye direction v (unit, from the surface
// to the eye) points exactly at the unit direction l: the half vector.
dvec3 half_vector(const dvec3& l, const dvec3& v) { return glm::normalize(l + v); }

// ---------------------------------------------------------------------------------------
// The cases.

StressCase well_conditioned(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials;
    for (int k = 0; k < 8; ++k)
        materials.push_back(ordinary_material(rng, rng.log_uniform(1, 128)));
    std::vector<ClsLight> lights = {
        point_light(dvec3(2, 2, 1), dvec3(1, 0.1, 0.01), random_colour(rng), random_colour(rng)),
        point_light(dvec3(-3, 1, -2), dvec3(0.5, 0.2, 0.05), random_colour(rng), random_colour(rng)),
        directional_light(dvec3(0.2, 1, 0.5), random_colour(rng, 0, 0.5), random_colour(rng, 0, 0.5))};
    Builder b("well_conditioned", "random P in the view (|P| 1..20), N of length 0.5..2, 3 lights, colours 0..1, n 1..128",
              n, make_inputs(lights, materials), {BoundKind::Absolute, 1e-5, 0});
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 20);
        dvec3 nn = rng.unit() * rng.uniform(0.5, 2);
        b.add(p, nn, static_cast<uint32_t>(rng.below(8)));
    }
    return b.finish();
}

// A pixel whose normal is the half vector between the light and the eye tilted by an
// angle whose deficit 1 - R.V spans [lo_delta, hi_delta] (log-uniform; 0 for one in 20).
void add_near_mirror(Builder& b, Random& rng, const dvec3& light, double lo_delta, double hi_delta,
                     uint32_t material)
{
    dvec3 p = rng.in_view(0.4) * rng.uniform(2, 6);
    dvec3 l = glm::normalize(light - p), v = glm::normalize(-p);
    dvec3 h = half_vector(l, v);
    // Tilting N by a tilts R by 2a: 1 - R.V = 1 - cos 2a = 2 sin^2 a.
    double delta = rng.uniform() < 0.05 ? 0.0 : rng.log_uniform(lo_delta, hi_delta);
    double a = std::asin(std::sqrt(delta / 2));
    b.add(p, tilt(h, perpendicular(h), a * rng.sign()), material);
}

StressCase high_shininess(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials;
    const int count = 16;
    for (int k = 0; k < count; ++k) {
        double shininess = 128 * std::pow(1e4 / 128, k / double(count - 1)); // 128 .. 1e4
        materials.push_back(material(dvec4(0), dvec4(0.2), dvec4(0.3, 0.2, 0.1, 0.5), dvec4(1), shininess));
    }
    const dvec3 light(1, 2, 1);
    Builder b("high_shininess", "n 128..1e4, N near the mirror direction: 1-R.V from 1e-10 to 20/n",
              n, make_inputs({point_light(light)}, materials), {BoundKind::Relative, 1e-4, 1e-3});
    for (size_t i = 0; i < n; ++i) {
        const uint32_t m = static_cast<uint32_t>(rng.below(count));
        add_near_mirror(b, rng, light, 1e-10, 20.0 / materials[m].shininess, m);
    }
    return b.finish();
}

StressCase rv_near_one(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials;
    for (double s : {1.0, 10.0, 100.0, 1000.0, 3000.0, 1e4})
        materials.push_back(material(dvec4(0), dvec4(0.1), dvec4(0.2), dvec4(1), s));
    const dvec3 light(-1, 1.5, 0.5);
    Builder b("rv_near_one", "R.V within a few float ulp of 1 (1-R.V = 0..8 ulp), n 1..1e4", n,
              make_inputs({point_light(light, dvec3(1, 0, 0.1))}, materials), {BoundKind::Relative, 1e-4, 1e-3});
    for (size_t i = 0; i < n; ++i)
        add_near_mirror(b, rng, light, 1e-12, 8 * kFloatUlpAtOne,
                        static_cast<uint32_t>(rng.below(static_cast<int>(materials.size()))));
    return b.finish();
}

StressCase grazing(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials;
    for (int k = 0; k < 4; ++k)
        materials.push_back(ordinary_material(rng, rng.log_uniform(1, 128)));
    const dvec3 light(2, 3, 1);
    Builder b("grazing", "N.L within a few float ulp of 0 (either side), n 1..128", n,
              make_inputs({point_light(light, dvec3(1, 0.05, 0.01))}, materials), {BoundKind::Absolute, 1e-5, 0});
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 10);
        dvec3 l = glm::normalize(light - p);
        dvec3 t = perpendicular(l); // N perpendicular to L: N.L = 0
        double angle = rng.uniform(-8, 8) * kFloatUlpAtOne;
        dvec3 nn = tilt(t, l, angle) * rng.uniform(0.5, 2);
        b.add(p, nn, static_cast<uint32_t>(rng.below(4)));
    }
    return b.finish();
}

StressCase light_on_surface(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 16), ordinary_material(rng, 128)};
    // Light 0 sits near the eye at a scale where float positions 1e-30 apart exist; light
    // 1 is an ordinary light so that the pixels are lit besides.
    const dvec3 near_light(1e-25, -2e-25, -3e-25);
    const dvec3 light(1, 2, 2);
    Builder b("light_on_surface", "the light exactly at P (d = 0) or at d = 1e-30 .. 1e-3 of it", n,
              make_inputs({point_light(near_light, dvec3(1, 1, 1)), point_light(light, dvec3(1, 0, 0.01))},
                          materials),
              {BoundKind::Relative, 1e-5, 0.1});
    const ClsLight& l0 = b.c.inputs.lights[0];
    const ClsLight& l1 = b.c.inputs.lights[1];
    for (size_t i = 0; i < n; ++i) {
        const uint32_t m = static_cast<uint32_t>(rng.below(2));
        dvec3 nn = rng.unit();
        switch (rng.below(4)) {
        case 0: // exactly at light 0
            b.add_float(l0.position[0], l0.position[1], l0.position[2], float(nn.x), float(nn.y),
                        float(nn.z), m);
            break;
        case 1: // exactly at light 1
            b.add_float(l1.position[0], l1.position[1], l1.position[2], float(nn.x), float(nn.y),
                        float(nn.z), m);
            break;
        case 2: // 1e-30 .. 1e-27 from light 0
            b.add(light_position(l0) + rng.unit() * rng.log_uniform(1e-30, 1e-27), nn, m);
            break;
        default: // a few ulp .. 1e-3 from light 1
            b.add(light_position(l1) + rng.unit() * rng.log_uniform(1e-6, 1e-3), nn, m);
            break;
        }
    }
    return b.finish();
}

StressCase far_and_near_positions(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 8), ordinary_material(rng, 64),
                                          ordinary_material(rng, 128)};
    std::vector<ClsLight> lights = {point_light(dvec3(2, 2, 2), dvec3(1, 1e-3, 1e-6)),
                                    point_light(dvec3(-3e19, 1e20, -1e20), dvec3(1, 0, 0)),
                                    point_light(dvec3(1e-20, 2e-20, -1e-20), dvec3(1, 0, 0))};
    Builder b("positions", "|P| of 1e20, 1e30, 1e-20 and 1e-40 (denormal), and P = 0 (at the eye)", n,
              make_inputs(lights, materials), {BoundKind::Relative, 1e-5, 0.1});
    const double scales[] = {1e20, 1e30, 1e-20, 1e-40, 0};
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view(0.8) * scales[rng.below(5)] * rng.uniform(0.5, 2);
        b.add(p, rng.unit(), static_cast<uint32_t>(rng.below(3)));
    }
    return b.finish();
}

StressCase normal_lengths(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 32), ordinary_material(rng, 128)};
    Builder b("normal_lengths", "|N| of 0, 1e-45 (denormal), 1e-30, 1e30 and 3e38", n,
              make_inputs({point_light(dvec3(1, 2, 1), dvec3(1, 0.1, 0)), directional_light(dvec3(-1, 1, 1))},
                          materials),
              {BoundKind::Relative, 1e-5, 0.1});
    const double lengths[] = {0, 1.4e-45, 1e-38, 1e-30, 1, 1e30, 3e38};
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 10);
        // Half the normals face the eye, half are random.
        dvec3 nn = rng.uniform() < 0.5 ? glm::normalize(-p + rng.unit() * 0.5) : rng.unit();
        double len = lengths[rng.below(7)];
        if (len < 1e-44) {
            // The smallest denormal: only one component can be non-zero.
            b.add_float(static_cast<float>(len), 0.0f, 0.0f, 0.0f, 0.0f, 0.0f, 0);
            continue;
        }
        b.add(p, nn * len, static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

StressCase attenuation(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 8), ordinary_material(rng, 128)};
    // Lights 0-3: kc, kl, kq each 0 or log-uniform in 1e-10 .. 1e10 (not all 0), at
    // distances 1e-3 .. 1e3. Lights 4 and 5 sit near the eye (|position| 1e-32, where
    // float points 1e-30 apart exist) with kc = 0, lit from 1e-30 to 1e30 away: 1/(kq d^2)
    // and 1/(kl d) over the whole float range, light 5 with colours of 1e30 so that a tiny
    // attenuation still shows.
    std::vector<ClsLight> lights;
    for (int k = 0; k < 4; ++k) {
        dvec3 att;
        do {
            for (int j = 0; j < 3; ++j)
                att[j] = rng.uniform() < 0.3 ? 0.0 : rng.log_uniform(1e-10, 1e10);
        } while (att == dvec3(0));
        lights.push_back(point_light(rng.unit() * 3.0, att, random_colour(rng), random_colour(rng)));
    }
    lights.push_back(point_light(rng.unit() * 1e-32, dvec3(0, 0, rng.log_uniform(1e-10, 1e10))));
    lights.push_back(point_light(rng.unit() * 1e-32, dvec3(0, rng.log_uniform(1e-10, 1e10), rng.log_uniform(1e-10, 1e10)),
                                 dvec4(1e30), dvec4(1e30)));
    Builder b("attenuation", "kc, kl, kq 0 or 1e-10 .. 1e10 at d 1e-3 .. 1e3; kc = 0 at d 1e-30 .. 1e30", n,
              make_inputs(lights, materials), {BoundKind::Relative, 1e-5, 0.1});
    for (size_t i = 0; i < n; ++i) {
        const int k = rng.below(6);
        const ClsLight& l = b.c.inputs.lights[k];
        const double d = k < 4 ? rng.log_uniform(1e-3, 1e3) : rng.log_uniform(1e-30, 1e30);
        dvec3 p = light_position(l) + rng.unit() * d;
        b.add(p, rng.unit(), static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

StressCase denormals(uint64_t seed, size_t n)
{
    Random rng(seed);
    auto some_denormal = [&](dvec4 c) {
        for (int j = 0; j < 4; ++j)
            if (rng.uniform() < 0.5)
                c[j] = rng.log_uniform(1.4e-45, 1e-38);
        return c;
    };
    std::vector<ClsMaterial> materials = {
        material(some_denormal(dvec4(0.1)), some_denormal(dvec4(0.2)), some_denormal(dvec4(0.7)),
                 some_denormal(dvec4(0.5)), 30),
        material(dvec4(0), dvec4(0.2), dvec4(0.7), dvec4(0.5), 1e-40)};
    std::vector<ClsLight> lights = {point_light(dvec3(2e-39, 1, 1), dvec3(1, 1e-40, 0)),
                                    point_light(dvec3(3e-41, -2e-40, 5e-39), dvec3(0, 0, 1))};
    Builder b("denormals", "denormal components in P, N, light positions, colours, attenuation, shininess",
              n, make_inputs(lights, materials), {BoundKind::Relative, 1e-5, 0.1});
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 5);
        dvec3 nn = rng.unit();
        for (int j = 0; j < 3; ++j) {
            if (rng.uniform() < 0.3)
                p[j] = rng.sign() * rng.log_uniform(1.4e-45, 1e-38);
            if (rng.uniform() < 0.3)
                nn[j] = rng.sign() * rng.log_uniform(1.4e-45, 1e-38);
        }
        if (rng.uniform() < 0.1) // a point within denormal distance of light 1
            p = light_position(lights[1]) + rng.unit() * 1e-39;
        b.add(p, nn, static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

StressCase colours(uint64_t seed, size_t n)
{
    Random rng(seed);
    auto pick = [&](double big) {
        dvec4 c;
        for (int j = 0; j < 4; ++j) {
            int k = rng.below(3);
            c[j] = k == 0 ? 0.0 : k == 1 ? big : rng.uniform();
        }
        return c;
    };
    std::vector<ClsMaterial> materials;
    for (int k = 0; k < 8; ++k)
        materials.push_back(material(pick(1e30), pick(1e30), pick(1e30), pick(1e30), rng.log_uniform(1, 128)));
    // Light colours of 0 and 1 (and 1e30 with material colours of 0 or 1 only would be a
    // different case: the products stay within the float range here).
    std::vector<ClsLight> lights = {point_light(dvec3(1, 2, 1), dvec3(1, 0, 0), pick(1), pick(1)),
                                    directional_light(dvec3(0, 1, 1), pick(1), pick(1))};
    Builder b("colours", "Ke, Ka, Kd, Ks channels each 0, 1e30 or 0..1; light colours 0, 1 or 0..1", n,
              make_inputs(lights, materials, pick(1)), {BoundKind::Relative, 1e-5, 0.1});
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 10);
        b.add(p, rng.unit(), static_cast<uint32_t>(rng.below(8)));
    }
    return b.finish();
}

StressCase overflow(uint64_t seed, size_t n)
{
    Random rng(seed);
    // Products beyond the float range: colours of 1e30 times light colours of 1e30, and
    // attenuation 1/(kq d^2) of 1e40 at d = 1e-20. The exact colour exceeds FLT_MAX: the
    // documented result is the saturated FLT_MAX, never Inf or NaN.
    std::vector<ClsMaterial> materials = {
        material(dvec4(0), dvec4(1e30, 0, 1, 0), dvec4(1e30, 1, 0, 0), dvec4(1e30, 0, 1, 1), 10),
        material(dvec4(1e30, 0, 0, 0), dvec4(0), dvec4(1, 0, 0.5, 1), dvec4(0, 1, 0, 0.5), 100)};
    std::vector<ClsLight> lights = {
        point_light(dvec3(1, 2, 1), dvec3(1, 0, 0), dvec4(1e30, 1, 1e30, 0), dvec4(1e30, 0, 1, 1e30)),
        point_light(dvec3(1e-20, 1e-20, -1e-20), dvec3(0, 0, 1), dvec4(1), dvec4(1))};
    Builder b("overflow", "colour products of 1e60 and attenuation of 1e40: saturate at FLT_MAX", n,
              make_inputs(lights, materials, dvec4(1e30, 0, 1, 1)), {BoundKind::Relative, 1e-5, 0.1});
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.uniform() < 0.5 ? rng.in_view() * rng.uniform(1, 10)
                                      : light_position(lights[1]) + rng.unit() * rng.log_uniform(1e-21, 1e-20);
        b.add(p, rng.unit(), static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

StressCase shininess_zero(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 0), ordinary_material(rng, 0)};
    const dvec3 light(1, 2, 1);
    Builder b("shininess_zero", "shininess 0: the power is 1 for every R.V, also R.V <= 0 and R.V = 1", n,
              make_inputs({point_light(light, dvec3(1, 0.1, 0))}, materials), {BoundKind::Relative, 1e-5, 0.1});
    for (size_t i = 0; i < n; ++i) {
        if (rng.uniform() < 0.3) {
            add_near_mirror(b, rng, light, 1e-12, 1e-6, static_cast<uint32_t>(rng.below(2)));
            continue;
        }
        b.add(rng.in_view() * rng.uniform(1, 10), rng.unit(), static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

StressCase non_finite(uint64_t seed, size_t n)
{
    Random rng(seed);
    std::vector<ClsMaterial> materials = {ordinary_material(rng, 16), ordinary_material(rng, 64)};
    Builder b("non_finite", "one in four pixels has a NaN, +Inf or -Inf in P or N: background, counted", n,
              make_inputs({point_light(dvec3(1, 2, 1), dvec3(1, 0.1, 0))}, materials),
              {BoundKind::Absolute, 1e-5, 0});
    const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                         -std::numeric_limits<float>::infinity()};
    for (size_t i = 0; i < n; ++i) {
        dvec3 p = rng.in_view() * rng.uniform(1, 10);
        dvec3 nn = rng.unit();
        float v[6] = {float(p.x), float(p.y), float(p.z), float(nn.x), float(nn.y), float(nn.z)};
        if (rng.uniform() < 0.25)
            v[rng.below(6)] = bad[rng.below(3)];
        b.add_float(v[0], v[1], v[2], v[3], v[4], v[5], static_cast<uint32_t>(rng.below(2)));
    }
    return b.finish();
}

struct CaseMaker {
    const char* name;
    std::function<StressCase(uint64_t, size_t)> make;
};

const std::vector<CaseMaker>& makers()
{
    static const std::vector<CaseMaker> list = {
        {"well_conditioned", well_conditioned}, {"high_shininess", high_shininess},
        {"rv_near_one", rv_near_one},           {"grazing", grazing},
        {"light_on_surface", light_on_surface}, {"positions", far_and_near_positions},
        {"normal_lengths", normal_lengths},     {"attenuation", attenuation},
        {"denormals", denormals},               {"colours", colours},
        {"overflow", overflow},                 {"shininess_zero", shininess_zero},
        {"non_finite", non_finite}};
    return list;
}

// The float the model's colour saturates to (the exact value clamped to the float range).
double saturate(double r)
{
    return std::fmin(std::fmax(r, -static_cast<double>(FLT_MAX)), static_cast<double>(FLT_MAX));
}

// The largest value each channel's terms could reach at this pixel: |Ke| + |Ka La| + sum
// over lights of att(d) (|Kd Ld| + |Ks Ls|), in double. The relative bounds' floor scales
// with it: an error is relative to the colour, or to 1e-3 of this where the colour is
// smaller (a specular term of 1e-20 next to a diffuse term of 1 is not held to 1e-5 of
// itself; the inputs' own rounding moves it by more).
void channel_scale(const StressCase& c, size_t i, double scale[4])
{
    const GBuffer& g = c.gbuffer;
    const ClsMaterial& m = c.inputs.materials[std::min<size_t>(g.material[i], c.inputs.materials.size() - 1)];
    const dvec3 p(g.px[i], g.py[i], g.pz[i]);
    for (int ch = 0; ch < 4; ++ch)
        scale[ch] = std::fabs(double(m.ke[ch])) + std::fabs(double(m.ka[ch]) * c.inputs.frame.ambient_sum[ch]);
    for (const ClsLight& l : c.inputs.lights) {
        double att = 1;
        if (l.position[3] != 0) {
            const double d = glm::length(light_position(l) - p);
            att = 1 / (l.attenuation[0] + d * (l.attenuation[1] + l.attenuation[2] * d));
        }
        for (int ch = 0; ch < 4; ++ch)
            scale[ch] += att * (std::fabs(double(m.kd[ch]) * l.diffuse[ch]) +
                                std::fabs(double(m.ks[ch]) * l.specular[ch]));
    }
    // Not capped at FLT_MAX: terms beyond the float range saturate, but their size is
    // still the scale of the rounding errors of what they are multiplied by.
    for (int ch = 0; ch < 4; ++ch)
        if (!std::isfinite(scale[ch]))
            scale[ch] = DBL_MAX;
}

template <typename Get>
StressResult evaluate_with(const StressCase& c, const ReferenceImage& ref, bool float_range, Get kernel_value)
{
    StressResult res;
    const GBuffer& g = c.gbuffer;
    const float* background = c.inputs.frame.background;
    for (size_t s = 0; s < c.samples; ++s) {
        const size_t i = g.index(static_cast<int>(s % g.width), static_cast<int>(s / g.width));
        if (!ref.valid[i]) {
            for (int ch = 0; ch < 4; ++ch)
                if (!(kernel_value(i, ch) == static_cast<double>(background[ch]))) {
                    ++res.wrong_invalid;
                    break;
                }
            continue;
        }
        ++res.samples;
        const double rv[4] = {ref.r[i], ref.g[i], ref.b[i], ref.a[i]};
        double scale[4] = {1, 1, 1, 1};
        if (c.bound.kind == BoundKind::Relative)
            channel_scale(c, i, scale);
        bool finite = true;
        for (int ch = 0; ch < 4; ++ch) {
            const double k = kernel_value(i, ch);
            const double r = float_range ? saturate(rv[ch]) : rv[ch];
            finite = finite && std::isfinite(k);
            double d = std::fabs(k - r);
            if (!std::isfinite(d))
                d = std::numeric_limits<double>::infinity();
            res.max_abs = std::max(res.max_abs, d);
            if (std::fabs(r) > 1e-3)
                res.max_rel = std::max(res.max_rel, d / std::fabs(r));
            const double e = c.bound.kind == BoundKind::Absolute
                                 ? d
                                 : d / std::max(std::fabs(r), c.bound.floor * scale[ch]);
            if (e > res.max_error || (res.samples == 1 && ch == 0)) {
                res.max_error = std::max(res.max_error, e);
                res.worst_pixel = i, res.worst_channel = ch;
                res.worst_kernel = k, res.worst_reference = rv[ch];
            }
        }
        res.non_finite += !finite;
    }
    return res;
}

} // namespace

std::vector<std::string> stress_case_names()
{
    std::vector<std::string> names;
    for (const CaseMaker& m : makers())
        names.push_back(m.name);
    return names;
}

StressCase make_stress_case(const std::string& name, uint64_t seed, size_t samples)
{
    // Each case draws from its own stream so that adding a case changes no other.
    uint64_t k = 0;
    for (const CaseMaker& m : makers()) {
        ++k;
        if (name == m.name)
            return m.make(seed * 0x100000001B3ull + k, samples);
    }
    std::string names;
    for (const CaseMaker& m : makers())
        names += std::string(names.empty() ? "" : ", ") + m.name;
    throw input_error("stress case \"", name, "\": no such case (expected one of ", names, ")");
}

std::vector<StressCase> make_stress_cases(uint64_t seed, size_t samples, size_t random_samples)
{
    std::vector<StressCase> cases;
    for (const CaseMaker& m : makers())
        cases.push_back(make_stress_case(m.name, seed,
                                         std::string(m.name) == "well_conditioned" ? random_samples : samples));
    return cases;
}

StressResult evaluate(const StressCase& c, const Image& kernel, const ReferenceImage& reference)
{
    CLS_CHECK(kernel.format == PixelFormat::Float && kernel.stride == c.gbuffer.stride);
    const PlaneVector<float>* planes[4] = {&kernel.r, &kernel.g, &kernel.b, &kernel.a};
    return evaluate_with(c, reference, true,
                         [&](size_t i, int ch) { return static_cast<double>((*planes[ch])[i]); });
}

StressResult evaluate(const StressCase& c, const ReferenceImage& kernel, const ReferenceImage& reference,
                      bool float_range)
{
    CLS_CHECK(kernel.stride == c.gbuffer.stride);
    const std::vector<double>* planes[4] = {&kernel.r, &kernel.g, &kernel.b, &kernel.a};
    return evaluate_with(c, reference, float_range, [&](size_t i, int ch) { return (*planes[ch])[i]; });
}

StressResult run_stress_case(OpenClRuntime& runtime, const StressCase& c, Precision precision,
                             PowerFormula power, const ReferenceImage& reference, ShadeStats* stats)
{
    ShadingInputs in = c.inputs;
    in.precision = precision;
    in.power = power;
    if (precision == Precision::Double)
        return evaluate(c, shade_device_double(runtime, c.gbuffer, in), reference, false);
    PixelShader shader(runtime);
    Image image;
    image.format = PixelFormat::Float;
    ShadeStats s = shader.shade(c.gbuffer, in, image);
    if (stats)
        *stats = s;
    return evaluate(c, image, reference);
}

std::string describe_pixel(const StressCase& c, size_t i)
{
    const GBuffer& g = c.gbuffer;
    const dvec3 p(g.px[i], g.py[i], g.pz[i]), n(g.nx[i], g.ny[i], g.nz[i]);
    char text[512];
    const ClsMaterial& m = c.inputs.materials[std::min<size_t>(g.material[i], c.inputs.materials.size() - 1)];
    int len = std::snprintf(text, sizeof text, "P=(%.9g,%.9g,%.9g) N=(%.9g,%.9g,%.9g) n=%g", p.x, p.y, p.z, n.x,
                            n.y, n.z, m.shininess);
    // Per light, in double: distance, N.L and 1 - R.V, the quantities the edges are about.
    const double ln = glm::length(n), lv = glm::length(p);
    for (size_t k = 0; k < c.inputs.lights.size() && k < 2 && len < 400; ++k) {
        const ClsLight& l = c.inputs.lights[k];
        dvec3 to = l.position[3] == 0 ? light_position(l) : light_position(l) - p;
        const double d = glm::length(to);
        if (!(d > 0 && ln > 0 && lv > 0)) {
            len += std::snprintf(text + len, sizeof text - len, " L%zu: d=%g", k, d);
            continue;
        }
        dvec3 ld = to / d, nd = n / ln, v = -p / lv;
        dvec3 r = 2 * glm::dot(nd, ld) * nd - ld;
        len += std::snprintf(text + len, sizeof text - len, " L%zu: d=%.3g N.L=%.3g 1-R.V=%.3g", k,
                             l.position[3] == 0 ? 0.0 : d, glm::dot(nd, ld), 1 - glm::dot(r, v));
    }
    return text;
}

StressCase combine_cases(const std::vector<StressCase>& cases)
{
    size_t total = 0;
    for (const StressCase& c : cases)
        total += c.samples;
    ShadingInputs inputs = make_inputs({}, {}, dvec4(0));
    std::vector<uint32_t> material_base;
    for (const StressCase& c : cases) {
        material_base.push_back(static_cast<uint32_t>(inputs.materials.size()));
        inputs.materials.insert(inputs.materials.end(), c.inputs.materials.begin(), c.inputs.materials.end());
        inputs.lights.insert(inputs.lights.end(), c.inputs.lights.begin(), c.inputs.lights.end());
        for (int k = 0; k < 4; ++k)
            inputs.frame.ambient_sum[k] += c.inputs.frame.ambient_sum[k];
    }
    inputs.frame.light_count = static_cast<uint32_t>(inputs.lights.size());
    inputs.frame.material_count = static_cast<uint32_t>(inputs.materials.size());
    Builder b("all", "every case's pixels in one G-buffer, lit by every case's lights", total, inputs,
              {BoundKind::Relative, 1e-4, 0.1});
    for (size_t k = 0; k < cases.size(); ++k) {
        const GBuffer& g = cases[k].gbuffer;
        for (size_t s = 0; s < cases[k].samples; ++s) {
            const size_t i = g.index(static_cast<int>(s % g.width), static_cast<int>(s / g.width));
            b.add_float(g.px[i], g.py[i], g.pz[i], g.nx[i], g.ny[i], g.nz[i], material_base[k] + g.material[i]);
        }
    }
    return b.finish();
}

std::pair<std::filesystem::path, std::filesystem::path>
write_case_files(const StressCase& c, const std::filesystem::path& dir, const std::string& stem)
{
    using nlohmann::json;
    auto array = [](const float* v, int n) {
        json a = json::array();
        for (int i = 0; i < n; ++i)
            a.push_back(static_cast<double>(v[i]));
        return a;
    };
    json lights = json::array();
    for (size_t k = 0; k < c.inputs.lights.size(); ++k) {
        const ClsLight& l = c.inputs.lights[k];
        const float none[4] = {0, 0, 0, 0};
        json light = {{"position", array(l.position, 4)},
                      {"space", "view"},
                      {"ambient", array(k == 0 ? c.inputs.frame.ambient_sum : none, 4)},
                      {"diffuse", array(l.diffuse, 4)},
                      {"specular", array(l.specular, 4)},
                      {"attenuation", array(l.attenuation, 3)}};
        if (std::isfinite(l.attenuation[3]))
            light["range"] = static_cast<double>(l.attenuation[3]);
        lights.push_back(light);
    }
    json materials = json::array();
    for (size_t k = 0; k < c.inputs.materials.size(); ++k) {
        const ClsMaterial& m = c.inputs.materials[k];
        materials.push_back({{"name", "m" + std::to_string(k)},
                             {"Ke", array(m.ke, 4)},
                             {"Ka", array(m.ka, 4)},
                             {"Kd", array(m.kd, 4)},
                             {"Ks", array(m.ks, 4)},
                             {"shininess", static_cast<double>(m.shininess)}});
    }
    json scene = {{"image", {{"width", c.gbuffer.width},
                             {"height", c.gbuffer.height},
                             {"background", array(c.inputs.frame.background, 4)}}},
                  {"lights", lights},
                  {"materials", materials},
                  {"objects", json::array({{{"mesh", "unused.obj"}}})}};
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    const std::filesystem::path exr = dir / (stem + ".exr"), scene_file = dir / (stem + ".json");
    write_gbuffer_exr(c.gbuffer, exr);
    auto write_text = [](const std::filesystem::path& file, const std::string& text) {
        std::ofstream out(file);
        out << text;
        if (!out)
            throw input_error(file.string(), ": cannot write the file");
    };
    write_text(scene_file, scene.dump(2) + "\n");
    write_text(dir / "unused.obj", "# placeholder: clshade shade ignores the scene's objects\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    return {exr, scene_file};
}

// ---------------------------------------------------------------------------------------

GBuffer make_sphere_gbuffer(int width, int height, double fovy_deg, double normal_scale)
{
    GBuffer g;
    g.allocate(width, height, false, ~size_t(0));
    const dvec3 centre(0, 0, -3);
    const double radius = 1;
    const double t = std::tan(fovy_deg * 0.5 * 3.14159265358979323846 / 180);
    const double aspect = static_cast<double>(width) / height;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            // Pixel centre on the image plane z = -1, row 0 at the top.
            dvec3 dir((2 * (x + 0.5) / width - 1) * t * aspect, (1 - 2 * (y + 0.5) / height) * t, -1);
            dir = glm::normalize(dir);
            // |o + s dir - c|^2 = r^2 with o = 0: s^2 - 2 s (dir.c) + |c|^2 - r^2 = 0.
            const double b = glm::dot(dir, centre);
            const double disc = b * b - (glm::dot(centre, centre) - radius * radius);
            if (disc < 0)
                continue;
            const double s = b - std::sqrt(disc);
            const dvec3 p = s * dir;
            const dvec3 n = (p - centre) / radius * normal_scale;
            const size_t i = g.index(x, y);
            g.px[i] = static_cast<float>(p.x), g.py[i] = static_cast<float>(p.y), g.pz[i] = static_cast<float>(p.z);
            g.nx[i] = static_cast<float>(n.x), g.ny[i] = static_cast<float>(n.y), g.nz[i] = static_cast<float>(n.z);
            g.material[i] = 0;
        }
    return g;
}

ShadingInputs make_highlight_inputs(const GBuffer& g, int x, int y, double shininess)
{
    const size_t i = g.index(x, y);
    CLS_CHECK(g.covered(i));
    const dvec3 p(g.px[i], g.py[i], g.pz[i]);
    const dvec3 n = glm::normalize(dvec3(g.nx[i], g.ny[i], g.nz[i]));
    const dvec3 v = glm::normalize(-p);
    const dvec3 l = 2 * glm::dot(n, v) * n - v; // the mirror direction of the eye
    ClsLight light = point_light(p + 2.0 * l, dvec3(1, 0.05, 0.02));
    ShadingInputs in = make_inputs({light},
                                   {material(dvec4(0), dvec4(0.2), dvec4(0.8, 0.5, 0.3, 0.6), dvec4(0.5), shininess)},
                                   dvec4(0.1, 0.1, 0.1, 1));
    store4(in.frame.background, dvec4(0, 0, 0, 1));
    return in;
}

KernelRun shade_with_options(OpenClRuntime& runtime, const GBuffer& g, const ShadingInputs& inputs,
                             const std::string& extra_options, KernelOutput output, int runs)
{
    const bool fp64 = inputs.precision == Precision::Double;
    CLS_CHECK(output != KernelOutput::Double || fp64);
    if (fp64 && !runtime.device().fp64)
        throw DeviceError("precision \"double\": the device " + runtime.device().name +
                          " has no cl_khr_fp64, expected a device with double precision");
    CLS_CHECK(!inputs.materials.empty());
    ShadingInputs in = inputs;
    in.light_cutoff = 0;
    ClsFrame frame = in.frame;
    frame.width = static_cast<uint32_t>(g.width);
    frame.height = static_cast<uint32_t>(g.height);
    frame.stride = static_cast<uint32_t>(g.stride);
    frame.tiles_x = static_cast<uint32_t>((g.stride + kLightTile - 1) / kLightTile);
    frame.light_count = static_cast<uint32_t>(in.lights.size());
    frame.material_count = static_cast<uint32_t>(in.materials.size());

    KernelRun run;
    ReferenceImage& out = run.colours;
    out.width = g.width, out.height = g.height, out.stride = g.stride;
    const size_t n = g.plane_size();
    out.r.assign(n, frame.background[0]);
    out.g.assign(n, frame.background[1]);
    out.b.assign(n, frame.background[2]);
    out.a.assign(n, frame.background[3]);
    out.valid.assign(n, 0);
    std::vector<uint32_t> chunks;
    for (size_t base = 0; base < n; base += kChunk) {
        bool any = false;
        for (size_t i = base; i < base + kChunk; ++i) {
            const bool ok = g.covered(i) && std::isfinite(g.px[i]) && std::isfinite(g.py[i]) &&
                            std::isfinite(g.pz[i]) && std::isfinite(g.nx[i]) && std::isfinite(g.ny[i]) &&
                            std::isfinite(g.nz[i]);
            out.valid[i] = ok;
            any = any || ok;
        }
        if (any)
            chunks.push_back(static_cast<uint32_t>(base));
    }
    KernelVariant variant = choose_variant(in, output != KernelOutput::Rgba8, false);
    variant.output_double = output == KernelOutput::Double;
    run.options = build_options(variant) + (extra_options.empty() ? "" : " " + extra_options);
    if (chunks.empty())
        return run;
    const int planes = output == KernelOutput::Rgba8 ? 1 : 4;
    const size_t element = output == KernelOutput::Double ? sizeof(double) : sizeof(float);
    std::vector<std::vector<unsigned char>> results(planes, std::vector<unsigned char>(n * element));
    cl::Kernel kernel = runtime.kernel("shade_pixels.cl", "shade_pixels", run.options);
    cl_call("running shade_pixels", [&] {
        ShadePixelsInputs args;
        const std::vector<uint32_t> no_lists;
        args.frame = &frame;
        args.materials = &in.materials;
        args.lights = &in.lights;
        args.gbuffer = &g;
        args.chunks = &chunks;
        args.tile_offsets = &no_lists;
        args.tile_lights = &no_lists;
        std::vector<cl::Buffer> outputs;
        for (int c = 0; c < planes; ++c)
            outputs.emplace_back(runtime.context(), CL_MEM_WRITE_ONLY, n * element);
        ShadePixelsLaunch launch(runtime, kernel, args, outputs);
        std::vector<cl::Event> done;
        runtime.queue().finish();
        const double cpu_before = process_cpu_ms();
        for (int r = 0; r < std::max(runs, 1); ++r)
            done.push_back(launch.enqueue());
        runtime.queue().finish();
        run.cpu_ms = (process_cpu_ms() - cpu_before) / static_cast<double>(done.size());
        for (int c = 0; c < planes; ++c)
            runtime.queue().enqueueReadBuffer(outputs[c], CL_TRUE, 0, n * element, results[c].data());
        for (cl::Event& e : done)
            run.kernel_ms.push_back(event_ms(e));
        return 0;
    });
    std::vector<double>* dest[4] = {&out.r, &out.g, &out.b, &out.a};
    for (size_t i = 0; i < n; ++i) {
        if (!out.valid[i])
            continue;
        for (int c = 0; c < 4; ++c) {
            double v;
            if (output == KernelOutput::Rgba8) {
                uint32_t packed;
                std::memcpy(&packed, &results[0][i * 4], 4);
                v = ((packed >> (8 * c)) & 0xFF) / 255.0;
            } else if (output == KernelOutput::Float) {
                float f;
                std::memcpy(&f, &results[c][i * 4], 4);
                v = f;
            } else {
                std::memcpy(&v, &results[c][i * 8], 8);
            }
            (*dest[c])[i] = v;
        }
    }
    return run;
}

ReferenceImage shade_device_double(OpenClRuntime& runtime, const GBuffer& g, const ShadingInputs& inputs)
{
    ShadingInputs in = inputs;
    in.precision = Precision::Double;
    return shade_with_options(runtime, g, in, "", KernelOutput::Double).colours;
}

} // namespace clshade::stress
