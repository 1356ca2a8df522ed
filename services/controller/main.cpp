// crane-controller --config FILE: the trolley tracking controller (see controller_node.h).
#include "controller_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "controller", &crane::services::ControllerNode::create);
}
