#include "crane/dispatch/effect_queue.h"

#include <type_traits>

namespace crane::dispatch {

void EffectQueue::push(Effects effects) {
  for (auto& effect : effects) {
    const Action& a = effect.action;
    if (std::holds_alternative<Log>(a) || std::holds_alternative<SendStop>(a)) {
      sinks_.apply(effect);  // never behind the disk
    } else if (std::holds_alternative<LookupJob>(a)) {
      sinks_.submit_store(effect);
    } else if (std::holds_alternative<StoreAppend>(a)) {
      const std::uint64_t seq = sinks_.submit_store(effect);
      if (seq > 0) lanes_[effect.lane].push_back(Held{seq, Effect{effect.lane, Log{}}});
    } else {
      auto& lane = lanes_[effect.lane];
      if (lane.empty()) {
        sinks_.apply(effect);
      } else {
        lane.push_back(Held{0, std::move(effect)});
      }
    }
  }
  for (auto& [key, lane] : lanes_) drain(lane);
}

void EffectQueue::store_done(std::uint64_t seq) {
  if (seq > durable_) durable_ = seq;
  for (auto& [key, lane] : lanes_) drain(lane);
}

void EffectQueue::drain(std::deque<Held>& lane) {
  while (!lane.empty()) {
    Held& front = lane.front();
    if (front.barrier > 0) {
      if (front.barrier > durable_) return;
    } else {
      sinks_.apply(front.effect);
    }
    lane.pop_front();
  }
}

std::size_t EffectQueue::held() const {
  std::size_t n = 0;
  for (const auto& [key, lane] : lanes_) {
    for (const auto& h : lane) n += h.barrier == 0 ? 1 : 0;
  }
  return n;
}

}  // namespace crane::dispatch
