#pragma once
// RAII ownership of HDF5 identifiers: each handle closes its object with the matching H5?close
// when it goes out of scope, so an exception thrown half-way through writing a group, a
// dataset or a file leaks nothing. Only io/ sources include this (and hdf5.h).
#include <hdf5.h>

#include <utility>

namespace millsim::io {

template <herr_t (*Close)(hid_t)>
class H5Handle {
 public:
  H5Handle() = default;
  explicit H5Handle(hid_t id) : id_(id) {}
  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  H5Handle(H5Handle&& o) noexcept : id_(std::exchange(o.id_, -1)) {}
  H5Handle& operator=(H5Handle&& o) noexcept {
    if (this != &o) reset(std::exchange(o.id_, -1));
    return *this;
  }
  ~H5Handle() { reset(); }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }  // NOLINT: handles pass straight into the C API
  bool valid() const { return id_ >= 0; }
  /// Close the object now; the status of the close (a flush that failed on a full disk).
  herr_t close() {
    herr_t st = 0;
    if (id_ >= 0) st = Close(id_);
    id_ = -1;
    return st;
  }
  void reset(hid_t id = -1) {
    close();
    id_ = id;
  }
  hid_t release() { return std::exchange(id_, -1); }

 private:
  hid_t id_ = -1;
};

using H5File = H5Handle<H5Fclose>;
using H5Group = H5Handle<H5Gclose>;
using H5Dataset = H5Handle<H5Dclose>;
using H5Space = H5Handle<H5Sclose>;
using H5Type = H5Handle<H5Tclose>;
using H5Attr = H5Handle<H5Aclose>;
using H5Plist = H5Handle<H5Pclose>;

}  // namespace millsim::io
