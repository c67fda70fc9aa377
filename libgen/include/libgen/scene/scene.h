// The loaded scene: planar faces (polygons as the input gave them, curved
// primitives already tessellated), their triangulation for ray tracing, a material
// for each side, object names and the length unit.
//
// Conventions: coordinates in scene units (genbsdf.md §2: X width, Y up, +Z into
// the room, device at z <= 0); `meters_per_unit` labels the unit. A face's front is
// the side from which its vertices run counter-clockwise (right-hand rule); its
// triangles keep that orientation, so a triangle's geometric normal
// cross(v1 - v0, v2 - v0) points to the front. A hit is on the front when
// dot(ray direction, normal) < 0 (material.h, side_of).
//
// materials[0] is always the invisible (void) material: a side that has it lets
// rays pass unchanged (Radiance void modifier; back of one-sided MGF materials).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <libgen/scene/material.h>
#include <libreduce/basis/vec.h>

namespace bsdf {

struct Bounds {
    Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
    Vec3 hi{-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
    bool empty() const { return !(lo.x <= hi.x); }
    void extend(Vec3 p) { lo = min(lo, p); hi = max(hi, p); }
    Vec3 size() const { return hi - lo; }
};

inline constexpr std::uint32_t kInvisibleMaterial = 0;

struct Triangle {
    std::array<std::uint32_t, 3> v;         // indices into Scene::vertices, counter-clockwise from the front
    std::array<std::uint32_t, 2> material;  // indexed by Side: [front], [back]
    std::uint32_t face;                     // index into Scene::faces
};

struct Face {
    std::vector<std::uint32_t> loop;        // polygon vertex indices, counter-clockwise from the front
    std::array<std::uint32_t, 2> material;  // [front], [back]
    std::uint32_t object;                   // index into Scene::objects
};

class Scene {
public:
    Scene();  // with materials[0] = Material::invisible() and objects[0] = "" (no object)

    std::vector<Vec3> vertices;
    std::vector<Face> faces;
    std::vector<Triangle> triangles;
    std::vector<Material> materials;
    std::vector<std::string> objects;
    double meters_per_unit = 1.0;

    // --- what the tracer needs -------------------------------------------------
    const Material& material(std::uint32_t tri, Side side) const {
        return materials[triangles[tri].material[static_cast<int>(side)]];
    }
    // Unit geometric normal of a triangle (toward its front).
    Vec3 normal(std::uint32_t tri) const;
    double area(std::uint32_t tri) const;

    // --- building ----------------------------------------------------------------
    std::uint32_t add_vertex(Vec3 p);
    // Appends a material; a material with the same name is not replaced (use
    // find_material first when names must be unique).
    std::uint32_t add_material(Material m);
    std::optional<std::uint32_t> find_material(const std::string& name) const;
    // Index of the object with this name, added if new.
    std::uint32_t object_index(const std::string& name);
    // Adds a planar polygon (>= 3 vertex indices) and its triangulation (ear
    // clipping in the polygon's best-fit plane; concave loops and seams allowed).
    // Returns the face index, or nullopt (nothing added) when the polygon has no
    // area. Planarity is the reader's business (polygon.h: analyse_polygon).
    std::optional<std::uint32_t> add_face(std::span<const std::uint32_t> loop, std::uint32_t front_material,
                                          std::uint32_t back_material, std::uint32_t object);
    // Appends all of `other` (vertices, materials by name, objects by name).
    void append(const Scene& other);
    // Radiance's -st for every material (Material::set_specular_threshold).
    void set_specular_threshold(double st);

    // --- summaries -----------------------------------------------------------------
    Bounds bounds() const;  // over vertices used by faces
    double total_area() const;
    std::size_t face_count() const { return faces.size(); }
    std::size_t triangle_count() const { return triangles.size(); }
    std::map<std::string, std::size_t> faces_per_object() const;
    std::map<std::string, std::size_t> faces_per_material() const;  // by front material name
    std::map<std::string, double> area_per_material() const;        // by front material name
};

}  // namespace bsdf
