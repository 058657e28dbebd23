// The observer kinds: one line each. A new kind is its file in this folder, a line here, and its test.
#include "observer.h"

#define TILEDEM_OBSERVER_KINDS(X) \
  X(timeseries_observer)          \
  X(vtk_observer)                 \
  X(checkpoint_observer)          \
  X(summary_observer)             \
  X(plots_observer)               \
  X(wall_forces_observer)         \
  X(section_picture_observer)     \
  X(granule_pictures_observer)    \
  X(compression_cycles_observer)  \
  X(density_map_observer)         \
  X(shear_cell_observer)          \
  X(repose_observer)              \
  X(discharge_observer)

namespace tiledem {

#define TILEDEM_DECLARE(f) ObserverKind f();
TILEDEM_OBSERVER_KINDS(TILEDEM_DECLARE)
#undef TILEDEM_DECLARE

const std::vector<ObserverKind>& observer_kinds() {
#define TILEDEM_ENTRY(f) f(),
  static const std::vector<ObserverKind> kinds{TILEDEM_OBSERVER_KINDS(TILEDEM_ENTRY)};
#undef TILEDEM_ENTRY
  return kinds;
}

const ObserverKind* find_observer_kind(const std::string& name) {
  for (const ObserverKind& k : observer_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace tiledem
