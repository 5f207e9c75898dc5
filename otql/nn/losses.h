// Flow-matching losses (OTQL paper eq. 1 and the EWFM baseline) and the NaN/Inf guard.
#pragma once

#include <torch/torch.h>

#include <stdexcept>
#include <string>

#include "otql/core/errors.h"
#include "otql/nn/flow.h"

namespace otql {

// Throws NumericalError naming `what` if `x` has a NaN or Inf (losses never go bad silently).
void check_finite(const torch::Tensor& x, const std::string& what);

// CFM loss over pairs: x_t = t a + (1 − t) z, target a − z,
//   L = mean_j w_j Σ_d m_jd (v(t_j, x_t | c_j) − (a_j − z_j))²_d   (w, m = 1 if undefined).
// `dim_mask` [B, D] masks the padded tail of action chunks that crossed an episode end.
torch::Tensor cfm_loss(VectorField& field, const torch::Tensor& z, const torch::Tensor& a, const torch::Tensor& c,
                       const torch::Tensor& t, const torch::Tensor& weights = {}, const torch::Tensor& dim_mask = {});

// EWFM weights: w_j = min(e^{λ A_j}, w_max) / mean(w), computed in log space (no overflow).
torch::Tensor ewfm_weights(const torch::Tensor& advantage, double lambda, double w_max);

}  // namespace otql
