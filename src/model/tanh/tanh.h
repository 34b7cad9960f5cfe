#pragma once
#include "model/family/family.h"

namespace mrid {
const Family& tanh_family();
}
