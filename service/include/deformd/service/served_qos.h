// The QoS of deformd's own endpoints under its configuration: its map reader's durability, and
// the liveliness and ownership of the writers it serves from (topics.h has the QoS both the
// daemon and its clients use).
#pragma once

#include "deformd/service/config.h"
#include "deformd/service/dds_entities.h"
#include "deformd/service/topics.h"

namespace deformd::service {

/// deformd's map reader: kOctomapQos with the configured durability (a VOLATILE reader matches
/// both latched and unlatched writers; a TRANSIENT_LOCAL one only latched ones).
inline constexpr EndpointQos OctomapReaderQos(MapDurability durability) {
  EndpointQos qos = kOctomapQos;
  qos.transient_local = durability == MapDurability::kTransientLocal;
  return qos;
}

/// `qos` for one of deformd's writers under `config`: the configured liveliness lease and, with
/// an ha role, EXCLUSIVE ownership at the configured strength for the writers whose samples
/// clients take answers and trajectories from (`owned`: replies, trajectories), so that a
/// standby's are taken only while no primary lives.
inline EndpointQos ServedQos(EndpointQos qos, const ServiceConfig& config, bool owned) {
  qos.liveliness_lease_s = config.liveliness_lease_s;
  if (owned && config.ha.role != HaRole::kNone) {
    qos.exclusive_ownership = true;
    qos.ownership_strength = config.ha.ownership_strength;
  }
  return qos;
}

}  // namespace deformd::service
