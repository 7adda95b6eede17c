// Maps the C++ error hierarchy to the Python exceptions users expect. Registered first, so any
// binding may throw sensorplan errors freely.
#include "sensorplan/errors.hpp"

#include <exception>

#include "bindings.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

void register_errors(py::module_& m) {
  (void)m;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileNotFound& e) {
      PyErr_SetString(PyExc_FileNotFoundError, e.what());
    } catch (const InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const ParseError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const Error& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });
}

}  // namespace sensorplan::bindings
