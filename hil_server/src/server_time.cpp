#include "server_time.hpp"

namespace xvert::hil {

void ServerTime::Summarise(ServerResult* r) const {
  r->server_downlink = downlink_.Summary();
  r->server_uplink = uplink_.Summary();
  r->server_downlink_code = downlink_code_.Summary();
  r->server_downlink_sendto = downlink_sendto_.Summary();
  r->server_uplink_wake = uplink_wake_.Summary();
  r->server_uplink_code = uplink_code_.Summary();
  r->server_uplink_write = uplink_write_.Summary();
}

}  // namespace xvert::hil
