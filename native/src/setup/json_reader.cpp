#include "setup/json_reader.hpp"

#include <cmath>

#include "core/error.hpp"

namespace semtwin::json_reader {

std::string printable(const std::string& text) {
  std::string out;
  for (unsigned char c : text) {
    if (c < 0x20 || c == 0x7f) {
      const char* hex = "0123456789abcdef";
      out += "\\u00";
      out += hex[c >> 4];
      out += hex[c & 15];
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

void Node::fail(const std::string& what) const {
  throw InvalidInput(*source_ + ": " + (path_.empty() ? std::string("<top>") : path_) + ": " + what);
}

const char* Node::type_name() const {
  switch (value_->type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::array: return "an array";
    case nlohmann::json::value_t::string: return "a string";
    case nlohmann::json::value_t::boolean: return "a boolean";
    default: return "a number";
  }
}

bool Node::has(const char* key) const { return value_->is_object() && value_->contains(key); }

Node Node::at(const char* key) const {
  if (!value_->is_object()) fail(std::string("expected an object, got ") + type_name());
  auto it = value_->find(key);
  if (it == value_->end()) fail(std::string("missing required field '") + key + "'");
  return Node(*it, path_.empty() ? key : path_ + "." + key, *source_);
}

Node Node::at(std::size_t index) const {
  if (!value_->is_array()) fail(std::string("expected an array, got ") + type_name());
  if (index >= value_->size()) fail("index " + std::to_string(index) + " out of range");
  return Node((*value_)[index], path_ + "[" + std::to_string(index) + "]", *source_);
}

std::size_t Node::size() const {
  if (!value_->is_array()) fail(std::string("expected an array, got ") + type_name());
  return value_->size();
}

void Node::only(std::initializer_list<const char*> allowed) const {
  if (!value_->is_object()) fail(std::string("expected an object, got ") + type_name());
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      fail("unknown field '" + printable(it.key()) + "' (expected one of: " + list + ")");
    }
  }
}

double Node::number() const {
  if (!value_->is_number()) fail(std::string("expected a number, got ") + type_name());
  double v = value_->get<double>();
  if (!std::isfinite(v)) fail("expected a finite number");
  return v;
}

double Node::positive() const {
  double v = number();
  if (!(v > 0)) fail("expected a positive number, got " + std::to_string(v));
  return v;
}

int Node::positive_int() const {
  if (!value_->is_number_integer() || value_->get<long long>() <= 0 ||
      value_->get<long long>() > 1000000)
    fail("expected a positive integer");
  return value_->get<int>();
}

bool Node::boolean() const {
  if (!value_->is_boolean()) fail(std::string("expected true or false, got ") + type_name());
  return value_->get<bool>();
}

std::string Node::string() const {
  if (!value_->is_string()) fail(std::string("expected a string, got ") + type_name());
  return value_->get<std::string>();
}

std::string Node::name() const {
  std::string s = string();
  if (s.empty()) fail("expected a non-empty name");
  for (char c : s) {
    bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
    if (!ok) fail("name '" + printable(s) + "' may hold only letters, digits, '_', '.' and '-'");
  }
  return s;
}

Eigen::Vector3d Node::vec3() const {
  if (size() != 3) fail("expected 3 numbers, got " + std::to_string(size()));
  return {at(std::size_t{0}).number(), at(1).number(), at(2).number()};
}

Eigen::Vector2d Node::vec2() const {
  if (size() != 2) fail("expected 2 numbers, got " + std::to_string(size()));
  return {at(std::size_t{0}).number(), at(1).number()};
}

double Node::number_or(const char* key, double fallback) const {
  return has(key) ? at(key).number() : fallback;
}
double Node::positive_or(const char* key, double fallback) const {
  return has(key) ? at(key).positive() : fallback;
}
std::string Node::string_or(const char* key, const std::string& fallback) const {
  return has(key) ? at(key).string() : fallback;
}
bool Node::boolean_or(const char* key, bool fallback) const {
  return has(key) ? at(key).boolean() : fallback;
}

}  // namespace semtwin::json_reader
