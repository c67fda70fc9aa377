// fastbsdf.generate: a genbsdf run from keyword arguments (issue 21), through
// the same library call as the genbsdf tool (libgen/job/genbsdf_job.h).
#pragma once

#include <functional>
#include <string>

#include <pybind11/pybind11.h>

namespace fastbsdf::python {

// Adds generate() and the Document class to the module; `load_xml` turns a
// document's XML into the module's Bsdf (Document.load).
void add_generate(pybind11::module_& m,
                  std::function<pybind11::object(const std::string& xml, const std::string& name)> load_xml);

}  // namespace fastbsdf::python
