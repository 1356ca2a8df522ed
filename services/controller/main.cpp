// crane-controller --config FILE [--crane ID | --cranes ID,ID,...|all]: the cranes' tracking controllers (see controller_node.h).
#include "controller_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "controller", &crane::services::ControllerNode::create, true);
}
