#pragma once
// Applies a dispatcher core's effects in order without ever waiting for the disk on the caller's
// thread (the event loop that also sends the 10 Hz heartbeat).
//
// In:  push(effects) with the effects of one core call; store_done(seq) when the store op with
//      that sequence number is on disk (or failed), on the same thread as push().
// Out: the sinks' calls. submit_store(op) starts a store op (asynchronously: e.g. on a
//      store::StoreWriter thread) and returns its sequence number; apply(effect) performs every
//      other effect at once.
// Rules: store ops are submitted at once, in the order the core emitted them (the store's order
//      is the core's). Every other effect of a lane waits until every store append that the core
//      emitted before it in that lane is durable; effects of other lanes do not wait. Log and
//      SendStop effects never wait. A LookupJob holds nothing back.
// The held effects are bounded by what the core emits while a write is outstanding (a stalled
// disk lets them pile up in memory: nothing is dropped).

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>

#include "crane/dispatch/effects.h"

namespace crane::dispatch {

class EffectQueue {
 public:
  struct Sinks {
    std::function<void(const Effect&)> apply;
    /// Starts a store op (StoreAppend or LookupJob) and returns its sequence number; sequence
    /// numbers increase by one per op and completions arrive in that order.
    std::function<std::uint64_t(const Effect&)> submit_store;
  };

  explicit EffectQueue(Sinks sinks) : sinks_(std::move(sinks)) {}

  void push(Effects effects);
  /// The store op `seq` (and every earlier one) is done.
  void store_done(std::uint64_t seq);

  /// Effects held back behind a store record (all lanes).
  std::size_t held() const;

 private:
  struct Held {
    std::uint64_t barrier = 0;  ///< > 0: wait until this store seq is durable (no effect)
    Effect effect;
  };
  void drain(std::deque<Held>& lane);

  Sinks sinks_;
  std::uint64_t durable_ = 0;  ///< every store op up to this seq is done
  std::map<std::string, std::deque<Held>> lanes_;
};

}  // namespace crane::dispatch
