#include "bindings.hpp"
#include "core/error.hpp"

namespace semtwin::python {

void bind_errors(pybind11::module_& m) {
  // semtwin.Error: valid input on which an operation failed. Bad input becomes ValueError.
  static pybind11::exception<semtwin::Error> error(m, "Error", PyExc_RuntimeError);
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const semtwin::InvalidInput& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const semtwin::Error& e) {
      error(e.what());
    }
  });
}

}  // namespace semtwin::python
