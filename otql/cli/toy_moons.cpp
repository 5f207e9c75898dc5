#include "otql/cli/common.h"
namespace otql::cli {
void register_toy(CLI::App& app, std::function<int()>& action) { (void)app; (void)action; }
}
