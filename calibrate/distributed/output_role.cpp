#include "calibrate/distributed/output_role.h"

#include "calibrate/distributed/ranks.h"

namespace triaxcal::calibrate::distributed {

namespace {
thread_local bool t_in_task = false;
}  // namespace

bool ThisThreadWritesOutputs() { return IsRoot() || t_in_task; }

TaskOutputs::TaskOutputs() : before_(t_in_task) { t_in_task = true; }
TaskOutputs::~TaskOutputs() { t_in_task = before_; }

}  // namespace triaxcal::calibrate::distributed
