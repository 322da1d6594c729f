#include <cstring>

#include "bindings.hpp"
#include "core/error.hpp"

namespace semtwin::python {

namespace {

// A message may quote bytes of the bad input (a file name, the JSON parser's "last read"), which
// need not be UTF-8: undecodable bytes become U+FFFD, so Python still gets the error, not a
// UnicodeDecodeError in its place.
void set_error(PyObject* type, const char* message) {
  PyObject* text = PyUnicode_DecodeUTF8(message, static_cast<Py_ssize_t>(std::strlen(message)), "replace");
  if (!text) return;  // the decode's own error is then set
  PyErr_SetObject(type, text);
  Py_DECREF(text);
}

}  // namespace

void bind_errors(pybind11::module_& m) {
  // semtwin.Error: valid input on which an operation failed. Bad input becomes ValueError.
  static pybind11::exception<semtwin::Error> error(m, "Error", PyExc_RuntimeError);
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const semtwin::InvalidInput& e) {
      set_error(PyExc_ValueError, e.what());
    } catch (const semtwin::Error& e) {
      set_error(error.ptr(), e.what());
    }
  });
}

}  // namespace semtwin::python
