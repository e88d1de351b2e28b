// Backends by name (backend.h).
#include "simslam/suite/backend.h"

#include "simslam/core/error.h"

namespace simslam {
namespace {

using Factory = std::unique_ptr<Backend> (*)(const BackendOptions&);
struct Entry {
  const char* name;
  Factory create;
};
const Entry kBackends[] = {{"local", CreateLocalBackend}, {"slurm", CreateSlurmBackend}};

}  // namespace

std::vector<std::string> BackendNames() {
  std::vector<std::string> names;
  for (const Entry& e : kBackends) names.emplace_back(e.name);
  return names;
}

std::unique_ptr<Backend> CreateBackend(const std::string& name, const BackendOptions& options) {
  for (const Entry& e : kBackends) {
    if (name == e.name) return e.create(options);
  }
  std::string known;
  for (const std::string& n : BackendNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("--backend: unknown backend '" + name + "' (" + known + ")");
}

}  // namespace simslam
