// crane-simulator --config FILE: the simulated crane (see simulator_node.h).
#include "simulator_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "simulator", &crane::services::SimulatorNode::create);
}
