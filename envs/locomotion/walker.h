// The two walking robots of OGBench's locomaze (ant.h, humanoid.h).
#pragma once

namespace otql::locomotion {
enum class Walker { Ant, Humanoid };
}  // namespace otql::locomotion
