#include <libgen/scene/scene.h>

#include <libgen/scene/polygon.h>

#include <cmath>

namespace bsdf {

Scene::Scene() {
    materials.push_back(Material::invisible());
    objects.emplace_back();
}

Vec3 Scene::normal(std::uint32_t tri) const {
    const Triangle& t = triangles[tri];
    return normalize(cross(vertices[t.v[1]] - vertices[t.v[0]], vertices[t.v[2]] - vertices[t.v[0]]));
}

double Scene::area(std::uint32_t tri) const {
    const Triangle& t = triangles[tri];
    return 0.5 * length(cross(vertices[t.v[1]] - vertices[t.v[0]], vertices[t.v[2]] - vertices[t.v[0]]));
}

std::uint32_t Scene::add_vertex(Vec3 p) {
    vertices.push_back(p);
    return std::uint32_t(vertices.size() - 1);
}

std::uint32_t Scene::add_material(Material m) {
    materials.push_back(std::move(m));
    return std::uint32_t(materials.size() - 1);
}

std::optional<std::uint32_t> Scene::find_material(const std::string& name) const {
    for (std::size_t i = materials.size(); i-- > 0;)  // the latest definition wins
        if (materials[i].name() == name) return std::uint32_t(i);
    return std::nullopt;
}

std::uint32_t Scene::object_index(const std::string& name) {
    for (std::size_t i = objects.size(); i-- > 0;)
        if (objects[i] == name) return std::uint32_t(i);
    objects.push_back(name);
    return std::uint32_t(objects.size() - 1);
}

std::optional<std::uint32_t> Scene::add_face(std::span<const std::uint32_t> loop, std::uint32_t front_material,
                                             std::uint32_t back_material, std::uint32_t object) {
    if (loop.size() == 3) {  // fast path for meshes: no triangulation to do
        const Vec3 a = vertices[loop[0]], b = vertices[loop[1]], c = vertices[loop[2]];
        const Vec3 n = cross(b - a, c - a);
        if (!(dot(n, n) > 0) || !std::isfinite(dot(n, n))) return std::nullopt;
        const auto face = std::uint32_t(faces.size());
        faces.push_back(Face{{loop[0], loop[1], loop[2]}, {front_material, back_material}, object});
        triangles.push_back(Triangle{{loop[0], loop[1], loop[2]}, {front_material, back_material}, face});
        return face;
    }
    std::vector<Vec3> pts;
    pts.reserve(loop.size());
    for (std::uint32_t v : loop) pts.push_back(vertices[v]);
    const auto tris = triangulate_polygon(pts);
    if (tris.empty()) return std::nullopt;
    const auto face = std::uint32_t(faces.size());
    faces.push_back(Face{std::vector<std::uint32_t>(loop.begin(), loop.end()), {front_material, back_material}, object});
    for (const auto& t : tris)
        triangles.push_back(Triangle{{loop[t[0]], loop[t[1]], loop[t[2]]}, {front_material, back_material}, face});
    return face;
}

void Scene::set_specular_threshold(double st) {
    for (Material& m : materials) m.set_specular_threshold(st);
}

void Scene::append(const Scene& other) {
    const auto voff = std::uint32_t(vertices.size());
    vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
    std::vector<std::uint32_t> mat_map(other.materials.size(), kInvisibleMaterial);
    for (std::size_t i = 1; i < other.materials.size(); ++i) {
        // Same name and same definition: shared; otherwise a new entry.
        const auto found = find_material(other.materials[i].name());
        mat_map[i] = (found && materials[*found] == other.materials[i]) ? *found : add_material(other.materials[i]);
    }
    std::vector<std::uint32_t> obj_map(other.objects.size(), 0);
    for (std::size_t i = 1; i < other.objects.size(); ++i) obj_map[i] = object_index(other.objects[i]);
    const auto foff = std::uint32_t(faces.size());
    for (Face f : other.faces) {
        for (auto& v : f.loop) v += voff;
        f.material = {mat_map[f.material[0]], mat_map[f.material[1]]};
        f.object = obj_map[f.object];
        faces.push_back(std::move(f));
    }
    for (Triangle t : other.triangles) {
        for (auto& v : t.v) v += voff;
        t.material = {mat_map[t.material[0]], mat_map[t.material[1]]};
        t.face += foff;
        triangles.push_back(t);
    }
}

Bounds Scene::bounds() const {
    Bounds b;
    for (const Face& f : faces)
        for (std::uint32_t v : f.loop) b.extend(vertices[v]);
    return b;
}

double Scene::total_area() const {
    double a = 0;
    for (std::uint32_t i = 0; i < triangles.size(); ++i) a += area(i);
    return a;
}

std::map<std::string, std::size_t> Scene::faces_per_object() const {
    std::map<std::string, std::size_t> m;
    for (const Face& f : faces) ++m[objects[f.object]];
    return m;
}

std::map<std::string, std::size_t> Scene::faces_per_material() const {
    std::map<std::string, std::size_t> m;
    for (const Face& f : faces) ++m[materials[f.material[0]].name()];
    return m;
}

std::map<std::string, double> Scene::area_per_material() const {
    std::map<std::string, double> m;
    for (std::uint32_t i = 0; i < triangles.size(); ++i) m[materials[triangles[i].material[0]].name()] += area(i);
    return m;
}

}  // namespace bsdf
