// A minimal streaming JSON writer: numbers in full precision (%.17g), non-finite numbers as null
// (JSON has no Inf), so a trace says exactly what the simulator computed.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace uavmec::eval {

class Json {
 public:
  Json& BeginObject() { return Open('{'); }
  Json& EndObject() { return Close('}'); }
  Json& BeginArray() { return Open('['); }
  Json& EndArray() { return Close(']'); }
  Json& Key(const char* k) {
    Separate();
    String(k);
    out_ += ':';
    after_key_ = true;
    return *this;
  }
  Json& Number(double v) {
    Separate();
    if (!std::isfinite(v)) {
      out_ += "null";
      return *this;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    out_ += buf;
    return *this;
  }
  Json& Int(long long v) {
    Separate();
    out_ += std::to_string(v);
    return *this;
  }
  Json& Bool(bool v) {
    Separate();
    out_ += v ? "true" : "false";
    return *this;
  }
  Json& Null() {
    Separate();
    out_ += "null";
    return *this;
  }
  Json& Str(const std::string& s) {
    Separate();
    String(s);
    return *this;
  }
  // Inserts an already-encoded JSON value.
  Json& Raw(const std::string& json) {
    Separate();
    out_ += json;
    return *this;
  }
  template <typename It>
  Json& Numbers(It begin, It end) {
    BeginArray();
    for (; begin != end; ++begin) Number(*begin);
    return EndArray();
  }
  Json& Point(double x, double y) { return BeginArray().Number(x).Number(y).EndArray(); }

  const std::string& str() const { return out_; }
  void Clear() {
    out_.clear();
    first_ = true;
    after_key_ = false;
  }

 private:
  Json& Open(char c) {
    Separate();
    out_ += c;
    first_ = true;
    return *this;
  }
  Json& Close(char c) {
    out_ += c;
    first_ = false;
    return *this;
  }
  void Separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_) out_ += ',';
    first_ = false;
  }
  void String(const std::string& s) {
    out_ += '"';
    for (char ch : s) {
      switch (ch) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\t':
          out_ += "\\t";
          break;
        default:
          if (static_cast<unsigned char>(ch) < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", ch);
            out_ += buf;
          } else {
            out_ += ch;
          }
      }
    }
    out_ += '"';
  }

  std::string out_;
  bool first_ = true;
  bool after_key_ = false;
};

}  // namespace uavmec::eval
