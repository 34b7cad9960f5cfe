// The registered families. Adding a family: its folder under src/model/ and one line here.
#include "model/boucwen/family.h"
#include "model/boucwen_tanh/boucwen_tanh.h"
#include "model/boucwen_power/boucwen_power.h"
#include "model/family/family.h"
#include "model/spencer/spencer.h"
#include "model/tanh/tanh.h"

namespace mrid {

const std::vector<const Family*>& model_families() {
  static const std::vector<const Family*> families{
      &boucwen_family(),
      &boucwen_tanh_family(),
      &boucwen_power_family(),
      &tanh_family(),
      &spencer_family(),
  };
  return families;
}

}  // namespace mrid
