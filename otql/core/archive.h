// Small helpers for torch::serialize archives (checkpoints).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace otql {

// A fresh tensor read from `key`. (InputArchive::read into a defined tensor calls set_ on
// it, which fails when the dtype differs, so a reused variable is a trap.)
inline torch::Tensor read_tensor(torch::serialize::InputArchive& in, const std::string& key) {
  torch::Tensor t;
  in.read(key, t);
  return t;
}

// A copy of a vector as a 1-D tensor of `dtype` (T must match it).
template <class T>
torch::Tensor vector_tensor(const std::vector<T>& v, torch::Dtype dtype, int64_t n = -1) {
  return torch::from_blob(const_cast<T*>(v.data()), {n < 0 ? int64_t(v.size()) : n}, dtype).clone();
}

template <class T>
std::vector<T> tensor_vector(const torch::Tensor& t) {
  const auto c = t.contiguous();
  return std::vector<T>(c.data_ptr<T>(), c.data_ptr<T>() + c.numel());
}

}  // namespace otql
