// A JSON value together with where it sits in the file, so that every error names the field
// (e.g. "scenes/s.json: joints[2].limits[1]: expected a number, got a string").
#pragma once

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <initializer_list>
#include <string>

namespace semtwin::json_reader {

// `text` with control characters written as \u00XX: a key or name from the file can go into an
// error message (whose what() would end at a NUL) and onto a terminal.
std::string printable(const std::string& text);

class Node {
 public:
  Node(const nlohmann::json& value, std::string path, const std::string& source)
      : value_(&value), path_(std::move(path)), source_(&source) {}

  const std::string& path() const { return path_; }
  const nlohmann::json& raw() const { return *value_; }

  [[noreturn]] void fail(const std::string& what) const;

  bool has(const char* key) const;
  Node at(const char* key) const;  // required member
  Node at(std::size_t index) const;
  std::size_t size() const;  // array length; fails if not an array

  // Fails unless every member of this object is one of `allowed` (catches misspelt fields).
  void only(std::initializer_list<const char*> allowed) const;

  double number() const;
  double positive() const;
  int positive_int() const;
  bool boolean() const;
  std::string string() const;
  std::string name() const;  // non-empty, letters, digits, '_', '.', '-'
  Eigen::Vector3d vec3() const;
  Eigen::Vector2d vec2() const;

  double number_or(const char* key, double fallback) const;
  double positive_or(const char* key, double fallback) const;
  std::string string_or(const char* key, const std::string& fallback) const;
  bool boolean_or(const char* key, bool fallback) const;

 private:
  const char* type_name() const;
  const nlohmann::json* value_;
  std::string path_;
  const std::string* source_;
};

}  // namespace semtwin::json_reader
