// crane-simulator --config FILE [--crane ID | --cranes ID,ID,...|all]: the simulated cranes (see simulator_node.h).
#include "simulator_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "simulator", &crane::services::SimulatorNode::create, true);
}
