// `otql list tasks`: the task registry.
#include <iostream>

#include "agents/catalog.h"
#include "envs/registry.h"
#include "otql/cli/common.h"

namespace otql::cli {

void register_list(CLI::App& app, std::function<int()>& action) {
  auto* list = app.add_subcommand("list", "print a registry");
  list->require_subcommand(1);
  auto* tasks = list->add_subcommand("tasks", "registered tasks");
  tasks->callback([&action] {
    action = [] {
      for (const auto& t : registered_tasks()) std::cout << t.name << "  " << t.description << "\n";
      return 0;
    };
  });
  auto* agents = list->add_subcommand("agents", "registered agents");
  agents->callback([&action] {
    action = [] {
      for (const auto& [name, description] : agent_catalog()) std::cout << name << "  " << description << "\n";
      return 0;
    };
  });
}

}  // namespace otql::cli
