// The checks of every request before it reaches the policy or the episode store. Each returns
// "" for a good message, else "<field>: <what is wrong>" (the INVALID_ARGUMENT text), and never
// throws for any message the protobuf parser accepted (tests/serve/test_serve_fuzz.cpp feeds
// random and truncated bytes).
#pragma once

#include <string>

#include "otql/data/dataset.h"
#include "otql/serve/spec.h"
#include "otql_policy.pb.h"

namespace otql::serve {

// Widths, finite values, one image per camera of the right size and dtype, an instruction only
// for a policy that takes one and at most kMaxInstructionBytes long.
constexpr int64_t kMaxInstructionBytes = 4096;
std::string check_act_request(const v1::ActRequest& r, const PolicySpec& spec);

// `field` names the image in the message ("images[0]", "steps[3].images[0]").
std::string check_image(const v1::Image& im, const CameraSpec& cam, const std::string& field);

// An episode in the dataset layout (docs/datasets.md, one episode): observations[t] = steps[t].state,
// next_observations[t] = steps[t+1].state (final_state for the last step), terminals[t] =
// steps[t].success, rewards[t] = steps[t].reward (has_rewards) or success - 1, episode_ends at
// the last row, timeouts there when `timeout`. The episode ends at its first success (steps
// after it are dropped: a terminal ends its episode in the layout). A policy with cameras: every
// step's images and final_images are checked and stored (images/<camera>[t] = steps[t].images,
// next_images/<camera>[t] = steps[t+1].images, final_images for the last step); a state-only
// policy refuses images. Every action within [spec.action_low, spec.action_high] (+1e-5: the
// policy's own clipped outputs pass). At most kMaxEpisodeSteps steps.
constexpr int64_t kMaxEpisodeSteps = 100000;
std::string decode_episode(const v1::Episode& e, const PolicySpec& spec, TransitionData& out);

}  // namespace otql::serve
