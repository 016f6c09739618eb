// Shared vocabulary of the nn library: a minimal non-owning span (C++17 has no std::span) and the
// Eigen aliases every class uses. Batches are always columns: a D x B matrix holds B samples.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <type_traits>

namespace uavmec::nn {

// A view of `size` contiguous elements owned by someone else. Cheap to copy; never owns.
template <typename T>
class Span {
 public:
  constexpr Span() = default;
  constexpr Span(T* data, std::size_t size) : data_(data), size_(size) {}
  // A mutable span converts to a read-only one.
  template <typename U, typename = std::enable_if_t<std::is_same_v<const U, T>>>
  constexpr Span(Span<U> other) : data_(other.data()), size_(other.size()) {}

  constexpr T* data() const { return data_; }
  constexpr std::size_t size() const { return size_; }
  constexpr bool empty() const { return size_ == 0; }
  constexpr T& operator[](std::size_t i) const { return data_[i]; }
  constexpr T* begin() const { return data_; }
  constexpr T* end() const { return data_ + size_; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
template <typename Scalar>
using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
template <typename Scalar>
using RowVectorX = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

// Read-only matrix argument. Binds without a copy to a matrix or to a block of its columns (a
// minibatch), since both are column-major with unit inner stride.
template <typename Scalar>
using ConstMatrixRef = Eigen::Ref<const MatrixX<Scalar>, 0, Eigen::OuterStride<>>;
template <typename Scalar>
using ConstVectorRef = Eigen::Ref<const VectorX<Scalar>>;
template <typename Scalar>
using ConstRowVectorRef = Eigen::Ref<const RowVectorX<Scalar>, 0, Eigen::InnerStride<>>;

// Views into flat buffers (parameters, activations).
template <typename Scalar>
using MatrixMap = Eigen::Map<MatrixX<Scalar>>;
template <typename Scalar>
using ConstMatrixMap = Eigen::Map<const MatrixX<Scalar>>;
template <typename Scalar>
using VectorMap = Eigen::Map<VectorX<Scalar>>;
template <typename Scalar>
using ConstVectorMap = Eigen::Map<const VectorX<Scalar>>;

// A span seen as an Eigen column vector, for arithmetic over whole flat buffers.
template <typename T>
Eigen::Map<VectorX<std::remove_const_t<T>>> AsVector(Span<T> s) {
  static_assert(!std::is_const_v<T>, "use AsConstVector for read-only spans");
  return {s.data(), static_cast<Eigen::Index>(s.size())};
}
template <typename T>
Eigen::Map<const VectorX<std::remove_const_t<T>>> AsConstVector(Span<T> s) {
  return {s.data(), static_cast<Eigen::Index>(s.size())};
}

}  // namespace uavmec::nn
