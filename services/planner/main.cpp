// crane-planner --config FILE: the trajectory planner service (see planner_node.h).
#include "planner_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "planner", &crane::services::PlannerNode::create);
}
