#pragma once
#include "model/family/family.h"

namespace mrid {
const Family& boucwen_power_family();
}
