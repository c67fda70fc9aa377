#include "generate.h"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <filesystem>
#include <thread>
#include <vector>

#include <libgen/job/genbsdf_job.h>
#include <libgen/job/genbsdf_options.h>
#include <libreduce/core/error.h>
#include <libreduce/core/output_file.h>

namespace py = pybind11;

namespace fastbsdf::python {

namespace {

// A finished run: its XML, error estimates and the command it stands for.
struct Document {
    std::string xml, command, report;
    std::vector<std::string> warnings;
    std::function<py::object(const std::string&, const std::string&)> load_xml;
    void write(const std::filesystem::path& path) const { bsdf::write_output_file(path.string(), xml); }
};

// A number as a command-line word: integers without a point, others to 17
// significant digits (they read back exactly).
std::string word(const py::handle& v, const std::string& key) {
    if (py::isinstance<py::bool_>(v)) throw py::value_error("bad value for " + key + ": a number, not a bool");
    if (py::isinstance<py::int_>(v)) return std::to_string(v.cast<long long>());
    if (py::isinstance<py::float_>(v)) {
        const double x = v.cast<double>();
        char b[40];
        std::snprintf(b, sizeof b, "%.17g", x);
        // The shortest form that reads back the same, as Python's repr.
        for (int p = 1; p <= 17; ++p) {
            std::snprintf(b, sizeof b, "%.*g", p, x);
            if (std::strtod(b, nullptr) == x) break;
        }
        return b;
    }
    if (py::isinstance<py::str>(v)) return v.cast<std::string>();
    throw py::value_error("bad value for " + key + ": " + py::str(v).cast<std::string>());
}

bool truth(const py::handle& v, const std::string& key) {
    if (!py::isinstance<py::bool_>(v)) throw py::value_error(key + " takes True or False");
    return v.cast<bool>();
}

// genbsdf's words for the keyword arguments, in a fixed order.
std::vector<std::string> command_words(const py::kwargs& kw) {
    std::vector<std::string> w;
    py::dict left;
    for (auto item : kw) left[item.first] = item.second;
    auto take = [&](const char* key) -> py::object {
        if (!left.contains(key)) return py::none();
        py::object v = left[key];
        PyDict_DelItemString(left.ptr(), key);
        return v;
    };
    if (py::object v = take("threads"); !v.is_none()) w.insert(w.end(), {"-n", word(v, "threads")});
    if (py::object v = take("samples"); !v.is_none()) w.insert(w.end(), {"-c", word(v, "samples")});
    py::object tt = take("tensortree"), res = take("resolution");
    if (!tt.is_none()) {
        const std::string t = word(tt, "tensortree");
        if (t != "3" && t != "4") throw py::value_error("tensortree is 3 or 4, not " + t);
        w.push_back("-t" + t);
        if (!res.is_none()) w.push_back(word(res, "resolution"));
    } else if (!res.is_none()) {
        throw py::value_error("resolution needs tensortree=3 or 4");
    }
    if (py::object v = take("percentile"); !v.is_none()) w.insert(w.end(), {"-t", word(v, "percentile")});
    for (const char* key : {"forward", "backward", "colour", "reciprocity"}) {
        py::object v = take(key);
        if (v.is_none()) continue;
        const char letter = key[0] == 'r' ? 'a' : key[0] == 'c' ? 'C' : key[0];
        w.push_back(std::string(truth(v, key) ? "+" : "-") + letter);
    }
    if (py::object v = take("mgf"); !v.is_none()) w.push_back(truth(v, "mgf") ? "+mgf" : "-mgf");
    if (py::object v = take("geom"); !v.is_none()) {
        if (py::isinstance<py::bool_>(v) && !v.cast<bool>()) w.insert(w.end(), {"-geom", "meter"});
        else w.insert(w.end(), {"+geom", word(v, "geom")});
    }
    if (py::object v = take("dim"); !v.is_none()) {
        const auto seq = v.cast<std::vector<py::object>>();
        if (seq.size() != 6) throw py::value_error("dim takes six numbers: xmin xmax ymin ymax zmin zmax");
        w.push_back("-dim");
        for (const py::object& x : seq) w.push_back(word(x, "dim"));
    }
    if (py::object v = take("ropts"); !v.is_none()) w.insert(w.end(), {"-r", word(v, "ropts")});
    if (py::object v = take("fields"); !v.is_none()) w.insert(w.end(), {"-s", word(v, "fields")});
    if (py::object v = take("window6"); !v.is_none() && truth(v, "window6")) w.push_back("-W");
    if (py::object v = take("klems"); !v.is_none()) w.insert(w.end(), {"--klems", word(v, "klems")});
    if (py::object v = take("target_error"); !v.is_none()) w.insert(w.end(), {"--target-error", word(v, "target_error")});
    if (py::object v = take("max_photons"); !v.is_none()) w.insert(w.end(), {"--max-photons", word(v, "max_photons")});
    if (py::object v = take("reduce"); !v.is_none()) w.insert(w.end(), {"--reduce", word(v, "reduce")});
    if (py::object v = take("split"); !v.is_none()) w.insert(w.end(), {"--split", word(v, "split")});
    if (py::object v = take("periodic"); !v.is_none()) w.insert(w.end(), {"--periodic", word(v, "periodic")});
    if (py::object v = take("seed"); !v.is_none()) w.insert(w.end(), {"--seed", word(v, "seed")});
    if (py::object v = take("bands"); !v.is_none()) {
        if (!py::isinstance<py::dict>(v)) throw py::value_error("bands is a dict of band name to file");
        for (auto item : v.cast<py::dict>())
            w.insert(w.end(), {"--band", word(item.first, "bands"), word(item.second, "bands")});
    }
    if (py::object v = take("conductivity"); !v.is_none()) w.insert(w.end(), {"--conductivity", word(v, "conductivity")});
    if (py::len(left) > 0) {
        std::string names;
        for (auto item : left) names += (names.empty() ? "" : ", ") + item.first.cast<std::string>();
        throw py::value_error("unknown option " + names);
    }
    return w;
}

void require_file(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        PyErr_SetString(PyExc_FileNotFoundError, (path + ": no such file").c_str());
        throw py::error_already_set();
    }
}

Document generate(const py::object& inputs, py::object progress, const py::kwargs& kw,
                  const std::function<py::object(const std::string&, const std::string&)>& load_xml) {
    std::vector<std::string> files;
    if (py::isinstance<py::str>(inputs) || py::hasattr(inputs, "__fspath__")) {
        files.push_back(py::str(inputs).cast<std::string>());
    } else {
        for (auto f : inputs) files.push_back(py::str(f).cast<std::string>());
    }
    std::vector<std::string> args = command_words(kw);
    args.insert(args.end(), files.begin(), files.end());
    std::vector<std::string> argv{"genbsdf"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (std::string& a : argv) cargv.push_back(a.data());
    bsdf::job::Options o;
    try {
        o = bsdf::job::parse(int(cargv.size()), cargv.data());
    } catch (const bsdf::job::Usage& u) {
        throw py::value_error(u.why);
    }
    o.quiet = true;
    for (const std::string& f : o.inputs) require_file(f);
    for (const auto& b : o.bands) require_file(b.file);

    Document doc;
    doc.warnings = o.warnings;
    doc.load_xml = load_xml;
    std::atomic<bool> cancel{false};
    std::atomic<std::atomic<std::uint64_t>*> done{nullptr};
    std::atomic<std::uint64_t> total{0};
    bsdf::job::JobHooks hooks;
    hooks.keep_xml = true;
    hooks.cancel = &cancel;
    std::vector<std::string> warnings;
    hooks.warn = [&warnings](const std::string& m) { warnings.push_back(m); };  // read after the join
    hooks.start_band = [&](std::atomic<std::uint64_t>& d, std::uint64_t t, std::uint64_t, const std::string&) {
        total = t;
        done = &d;
        return std::shared_ptr<void>(nullptr, [&done](void*) { done = nullptr; });
    };
    hooks.round = [&](std::uint64_t t, const std::string&) { total = t; };
    const std::string command = bsdf::job::join_args(args);
    bsdf::job::JobResult result;
    std::exception_ptr failure;
    std::atomic<bool> finished{false};
    // The run goes on its own thread, the GIL released; this one wakes every
    // 50 ms to deliver Ctrl-C (KeyboardInterrupt: the run is cancelled, nothing
    // written) and the progress callback.
    std::thread worker([&] {
        try {
            result = bsdf::job::run(o, command, hooks);
        } catch (...) {
            failure = std::current_exception();
        }
        finished = true;
    });
    bool interrupted = false;
    std::exception_ptr callback_error;
    std::uint64_t last = 0;  // photons reported so far (between bands there is no counter)
    while (true) {
        {
            py::gil_scoped_release nogil;
            for (int k = 0; k < 10 && !finished; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        if (finished) break;
        if (PyErr_CheckSignals() != 0) {
            interrupted = true;
            cancel = true;
            break;
        }
        if (!progress.is_none()) {
            std::atomic<std::uint64_t>* d = done.load();
            if (d) last = std::max(last, d->load());
            try {
                progress(last, total.load());
            } catch (...) {
                callback_error = std::current_exception();
                cancel = true;
                break;
            }
        }
    }
    {
        py::gil_scoped_release nogil;
        worker.join();
    }
    if (interrupted) throw py::error_already_set();  // the KeyboardInterrupt PyErr_CheckSignals raised
    if (callback_error) std::rethrow_exception(callback_error);
    if (failure) {
        try {
            std::rethrow_exception(failure);
        } catch (const bsdf::job::Usage& u) {
            throw py::value_error(u.why);
        } catch (const bsdf::Cancelled&) {
            throw py::value_error("cancelled");
        }
    }
    if (!progress.is_none()) progress(total.load(), total.load());
    doc.warnings.insert(doc.warnings.end(), warnings.begin(), warnings.end());
    doc.xml = std::move(result.xml);
    doc.command = command;
    doc.report = bsdf::job::error_report(result);
    return doc;
}

}  // namespace

void add_generate(py::module_& m, std::function<py::object(const std::string&, const std::string&)> load_xml) {
    py::class_<Document>(m, "Document", "A generated BSDF: its XML, error estimates and command")
        .def("write", &Document::write, py::arg("path"), "write the XML to path (atomically)")
        .def_readonly("xml", &Document::xml)
        .def_readonly("command", &Document::command, "the genbsdf arguments this run stands for")
        .def_readonly("warnings", &Document::warnings)
        .def_property_readonly("errors",
                               [](const Document& d) { return py::module_::import("json").attr("loads")(d.report); })
        .def("load", [](const Document& d) { return d.load_xml(d.xml, "generated"); }, "the document as a Bsdf");
    m.def(
        "generate",
        [load_xml](const py::object& inputs, py::object progress, const py::kwargs& kw) {
            return generate(inputs, progress, kw, load_xml);
        },
        py::arg("inputs"), py::arg("progress") = py::none(),
        "genbsdf on the input files, options as keywords (tensortree=4, resolution=6, samples=2000, "
        "target_error=1.5, forward=True, backward=True, dim=(...), seed=1, threads=0, bands={'Solar': file}, "
        "ropts='-ab 5', reduce='noise', percentile=90, colour=True, reciprocity=True, geom='meter', fields='m=..', "
        "window6=True, klems='full', max_photons=N, split=K, periodic='xy', conductivity=K); progress(done, "
        "total) is called a few times a second. Returns a Document.");
}

}  // namespace fastbsdf::python
