// crane-dispatcher --config FILE: the job manager (see dispatcher_node.h).
#include "dispatcher_node.h"

int main(int argc, char** argv) {
  return crane::dds::service_main(argc, argv, "dispatcher", &crane::services::DispatcherNode::create);
}
