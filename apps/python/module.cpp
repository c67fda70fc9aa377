// The Python package fastbsdf (issue 21): BSDF files loaded, evaluated, sampled
// and integrated by the library bsdfquery and checkbsdf use, genbsdf's runs,
// and the tensor-tree reducer on numpy arrays. A thin layer: every number comes
// from libreduce / libgen; this file converts arguments and errors.
//
// Directions, as bsdfquery and pyradiance take them: arrays of (theta, phi) in
// degrees, shape (N, 2), or of unit vectors, shape (N, 3); a single direction
// may be given as a flat sequence. Both point away from the surface (Radiance's
// convention; bsdfquery --help).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include <libreduce/bsdf/bsdf.h>
#include <libreduce/core/error.h>
#include <libreduce/tree/grid.h>
#include <libreduce/tree/tensor_tree.h>
#include <libreduce/tree/tree_text.h>
#include <libreduce/xml/xml_reader.h>

#include "generate.h"

namespace py = pybind11;
using namespace bsdf;

namespace {

// An (N, 2) array of degrees or an (N, 3) array of vectors as unit vectors.
std::vector<Vec3> directions(const py::array_t<double, py::array::c_style | py::array::forcecast>& a,
                             const char* what) {
    const py::buffer_info b = a.request();
    std::size_t n = 0, k = 0;
    if (b.ndim == 1) n = 1, k = std::size_t(b.shape[0]);
    else if (b.ndim == 2) n = std::size_t(b.shape[0]), k = std::size_t(b.shape[1]);
    if (!(k == 2 || k == 3) || b.ndim > 2)
        throw py::value_error(std::string(what) + ": give (theta, phi) in degrees, shape (N, 2), or unit vectors, "
                                                  "shape (N, 3)");
    const double* p = static_cast<const double*>(b.ptr);
    std::vector<Vec3> v(n);
    constexpr double deg = 3.14159265358979323846 / 180;
    for (std::size_t i = 0; i < n; ++i) {
        const double* q = p + i * k;
        if (k == 2) {
            const double t = q[0] * deg, f = q[1] * deg;
            v[i] = {std::sin(t) * std::cos(f), std::sin(t) * std::sin(f), std::cos(t)};
        } else {
            const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
            if (!(len > 0) || !std::isfinite(len)) throw py::value_error(std::string(what) + ": a zero or non-finite vector");
            v[i] = {q[0] / len, q[1] / len, q[2] / len};
        }
    }
    return v;
}

BlockDirection block_of(const std::string& name) {
    const auto d = parse_direction(name);
    if (!d)
        throw py::value_error("unknown block '" + name +
                              "' (Transmission Front, Transmission Back, Reflection Front or Reflection Back)");
    return *d;
}

std::string band_name(Spectrum s) {
    const std::string_view k = spectrum_keyword(s);
    return k.empty() ? "Other" : std::string(k);
}

// A loaded file: the document and one Bsdf per band it has blocks of.
class PyBsdf {
public:
    explicit PyBsdf(BsdfDocument doc) : doc_(std::move(doc)) {
        for (const DataBlock& b : doc_.blocks) {
            Spectrum s = b.spectrum;
            if (s == Spectrum::CieY) s = Spectrum::Visible;
            if (s == Spectrum::CieX || s == Spectrum::CieZ || s == Spectrum::CieU || s == Spectrum::CieV) continue;
            const std::string name = band_name(s);
            if (bands_.count(name)) continue;
            order_.push_back(name);
            bands_.emplace(name, std::make_shared<const Bsdf>(doc_, s));
        }
        if (order_.empty()) throw InputError(FileLoc{doc_.source, 0}, "no BSDF data block");
    }

    const Bsdf& band(const std::string& name) const {
        // Default: Visible (CIE Y), as bsdfquery and Radiance evaluate; else the first band.
        const std::string want = !name.empty() ? name : bands_.count("Visible") ? "Visible" : order_.front();
        const auto it = bands_.find(want);
        if (it == bands_.end()) {
            std::string have;
            for (const auto& n : order_) have += (have.empty() ? "" : ", ") + n;
            throw py::value_error("no band '" + name + "' in " + doc_.source + " (it has " + have + ")");
        }
        return *it->second;
    }

    py::array_t<double> eval(const py::array_t<double, py::array::c_style | py::array::forcecast>& in,
                             const py::array_t<double, py::array::c_style | py::array::forcecast>& out,
                             const std::string& band_name, bool radiance) const {
        const std::vector<Vec3> a = directions(in, "incident directions"), b = directions(out, "exiting directions");
        if (a.size() != b.size() && a.size() != 1 && b.size() != 1)
            throw py::value_error("eval: " + std::to_string(a.size()) + " incident and " + std::to_string(b.size()) +
                                  " exiting directions (give as many of each, or one of either)");
        const std::size_t n = std::max(a.size(), b.size());
        const Bsdf& f = band(band_name);
        py::array_t<double> r{py::ssize_t(n)};
        double* p = r.mutable_data();
        {
            py::gil_scoped_release nogil;
            for (std::size_t i = 0; i < n; ++i) {
                const Vec3& x = a[a.size() == 1 ? 0 : i];
                const Vec3& y = b[b.size() == 1 ? 0 : i];
                p[i] = radiance ? f.eval_radiance(x, y) : f.eval(x, y);
            }
        }
        return r;
    }

    py::array_t<double> dh(const py::array_t<double, py::array::c_style | py::array::forcecast>& in,
                           const std::string& band_name, const std::string& part) const {
        const std::vector<Vec3> a = directions(in, "incident directions");
        unsigned flags = kSampleAll;
        if (part == "R") flags = kSampleR | kSampleS | kSampleD;
        else if (part == "T") flags = kSampleT | kSampleS | kSampleD;
        else if (!part.empty() && part != "all") throw py::value_error("dh: part is 'R', 'T' or 'all', not '" + part + "'");
        const Bsdf& f = band(band_name);
        py::array_t<double> r{py::ssize_t(a.size())};
        for (std::size_t i = 0; i < a.size(); ++i) r.mutable_data()[i] = f.direct_hemi(a[i], flags);
        return r;
    }

    double hh(const std::string& block, const std::string& band_name) const {
        return band(band_name).hemi_hemi(block_of(block));
    }

    py::tuple sample(const py::array_t<double, py::array::c_style | py::array::forcecast>& in, py::object r,
                     py::object u, const std::string& band_name) const {
        const std::vector<Vec3> a = directions(in, "incident directions");
        const auto rr = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
        const auto uu = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(u);
        if (!rr || !uu || std::size_t(rr.size()) != a.size() || std::size_t(uu.size()) != 2 * a.size())
            throw py::value_error("sample: r needs one number and u two per incident direction");
        const Bsdf& f = band(band_name);
        py::array_t<double> dirs({py::ssize_t(a.size()), py::ssize_t(3)}), w{py::ssize_t(a.size())};
        for (std::size_t i = 0; i < a.size(); ++i) {
            const BsdfSample s = f.sample(a[i], rr.data()[i], {uu.data()[2 * i], uu.data()[2 * i + 1]});
            dirs.mutable_at(i, 0) = s.direction.x;
            dirs.mutable_at(i, 1) = s.direction.y;
            dirs.mutable_at(i, 2) = s.direction.z;
            w.mutable_data()[i] = s.weight;
        }
        return py::make_tuple(dirs, w);
    }

    // The block's Klems matrix as stored: [exiting, incident].
    py::array_t<double> klems(const std::string& block, const std::string& band_name) const {
        const DataBlock* b = band(band_name).data_block(block_of(block));
        if (!b) throw py::value_error("no block '" + block + "' in " + doc_.source);
        if (!b->is_matrix()) throw py::value_error(doc_.source + " holds tensor trees, not Klems matrices");
        const KlemsMatrix& m = b->matrix();
        py::array_t<double> r({py::ssize_t(m.exiting.size()), py::ssize_t(m.incident.size())});
        std::copy(m.values.begin(), m.values.end(), r.mutable_data());
        return r;
    }

    std::vector<std::string> blocks() const {
        std::vector<std::string> v;
        for (const DataBlock& b : doc_.blocks) {
            const std::string n(direction_name(b.direction));
            if (std::find(v.begin(), v.end(), n) == v.end()) v.push_back(n);
        }
        return v;
    }
    const std::vector<std::string>& bands() const { return order_; }
    py::object geometry() const {
        if (!doc_.geometry) return py::none();
        return py::str(doc_.geometry->mgf);
    }
    py::dict material() const {
        py::dict d;
        d["name"] = doc_.material.name;
        d["manufacturer"] = doc_.material.manufacturer;
        d["device_type"] = doc_.material.device_type;
        auto opt = [&](const char* k, const std::optional<double>& v) { d[k] = v ? py::object(py::float_(*v)) : py::none(); };
        opt("thickness", doc_.material.thickness);
        opt("width", doc_.material.width);
        opt("height", doc_.material.height);
        for (const auto& [k, v] : doc_.material.other) d[py::str(k)] = v;
        return d;
    }
    std::string structure() const { return std::string(structure_name(doc_.structure)); }
    const BsdfDocument& document() const { return doc_; }

private:
    BsdfDocument doc_;
    std::vector<std::string> order_;
    std::map<std::string, std::shared_ptr<const Bsdf>> bands_;
};

PyBsdf load(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        PyErr_SetString(PyExc_FileNotFoundError, (path + ": no such file").c_str());
        throw py::error_already_set();
    }
    return PyBsdf(read_bsdf_document(path));
}

// rttree_reduce on a numpy grid: rank 3 (N/2, N, N) or 4 (N, N, N, N) of BSDF
// values; returns the tree in Radiance's text.
std::string reduce(const py::array_t<float, py::array::c_style | py::array::forcecast>& a, double percentile,
                   bool reciprocity) {
    const py::buffer_info b = a.request();
    if (b.ndim != 3 && b.ndim != 4) throw py::value_error("reduce: a grid of rank 3 (N/2, N, N) or 4 (N, N, N, N)");
    const auto N = std::size_t(b.shape[b.ndim - 1]);
    int log2 = 0;
    while ((std::size_t(1) << log2) < N) ++log2;
    bool ok = (std::size_t(1) << log2) == N && log2 >= 1;
    for (int d = 0; d < b.ndim; ++d)
        ok = ok && std::size_t(b.shape[d]) == (b.ndim == 3 && d == 0 ? N / 2 : N);
    if (!ok) throw py::value_error("reduce: every axis must be the same power of 2 N >= 2 (rank 3: the first N/2)");
    Grid g(b.ndim, log2);
    std::copy(static_cast<const float*>(b.ptr), static_cast<const float*>(b.ptr) + a.size(), g.data());
    ReduceConfig rc;
    rc.percentile = percentile;
    rc.reciprocity_average = reciprocity;
    TensorTree t;
    {
        py::gil_scoped_release nogil;
        t = TensorTree::build(g, rc);
    }
    return encode_tree(t);
}

}  // namespace

PYBIND11_MODULE(_fastbsdf, m) {
    m.doc() = "fastbsdf: BSDFs of complex fenestration systems (Radiance and WINDOW 6 XML)";
    py::register_exception<UsageError>(m, "UsageError", PyExc_ValueError);
    py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

    py::class_<PyBsdf>(m, "Bsdf", "A BSDF XML file: every band's blocks, evaluated as Radiance's libBSDF would.")
        .def("eval", &PyBsdf::eval, py::arg("incident"), py::arg("exiting"), py::arg("band") = "",
             py::arg("radiance") = false,
             "f(in, out) in 1/sr, Lambertian parts included (bsdfquery's f); radiance=True: as SDevalBSDF")
        .def("dh", &PyBsdf::dh, py::arg("incident"), py::arg("band") = "", py::arg("part") = "all",
             "directional-hemispherical value per incident direction (part 'R', 'T' or 'all')")
        .def("hh", &PyBsdf::hh, py::arg("block"), py::arg("band") = "",
             "hemispherical-hemispherical value of a block, Lambertian part included")
        .def("sample", &PyBsdf::sample, py::arg("incident"), py::arg("r"), py::arg("u"), py::arg("band") = "",
             "exiting directions (N, 3) and weights (N,) drawn for random numbers r (N,) and u (N, 2)")
        .def("klems", &PyBsdf::klems, py::arg("block"), py::arg("band") = "",
             "a Klems block as stored, shape (exiting, incident)")
        .def_property_readonly("blocks", &PyBsdf::blocks)
        .def_property_readonly("bands", &PyBsdf::bands)
        .def_property_readonly("geometry", &PyBsdf::geometry, "the embedded MGF text, or None")
        .def_property_readonly("material", &PyBsdf::material)
        .def_property_readonly("structure", &PyBsdf::structure);
    m.def("load", &load, py::arg("path"), "load a BSDF XML file");
    m.def("reduce", &reduce, py::arg("grid"), py::arg("percentile") = 90.0, py::arg("reciprocity") = true,
          "rttree_reduce of a full-resolution grid (rank 3 or 4 numpy array); returns Radiance's tree text");
    fastbsdf::python::add_generate(m, [](const std::string& xml, const std::string& name) {
        return py::cast(PyBsdf(parse_bsdf_document(xml, name)));
    });
}
