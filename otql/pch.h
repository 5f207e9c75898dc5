// Precompiled header: torch is the expensive include (~17 s of a TU's compile time).
#pragma once
#include <torch/torch.h>
