// Internal: topic -> iox::capro::ServiceDescription (iceoryx headers stay inside transport/src).
#pragma once

#include <string>

#include "iceoryx_posh/capro/service_description.hpp"
#include "tofpipe/transport/topic.hpp"

namespace tofpipe::transport::detail {

inline iox::capro::IdString_t to_id_string(const std::string& text) {
  return iox::capro::IdString_t(iox::cxx::TruncateToCapacity, text.c_str(), text.size());
}

inline iox::capro::ServiceDescription to_service_description(const ServiceTriple& triple) {
  return iox::capro::ServiceDescription(to_id_string(triple.service), to_id_string(triple.instance),
                                        to_id_string(triple.event));
}

inline iox::NodeName_t to_node_name(const std::string& text) {
  return iox::NodeName_t(iox::cxx::TruncateToCapacity, text.c_str(), text.size());
}

}  // namespace tofpipe::transport::detail
