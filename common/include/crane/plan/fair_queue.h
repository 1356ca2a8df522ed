#pragma once
// A queue of work items that serves its lanes (cranes) in turn: the planner's queue of plan
// requests. Within a lane the items keep their order; across lanes pop() takes one item of each
// lane with work before a second of any, so a crane that sends many requests (or one whose plans
// are slow) delays another crane's request by at most one item per worker, not by its whole
// backlog. An item pushed with the id of one still queued replaces it in place (a newer attempt
// of the same job). Not thread-safe: its owner locks.

#include <cstddef>
#include <deque>
#include <list>
#include <optional>
#include <string>
#include <utility>

namespace crane::plan {

template <typename T>
class FairQueue {
 public:
  /// Queues `item` of `lane`; an item with the same `id` still queued in that lane is replaced.
  void push(const std::string& lane, const std::string& id, T item) {
    for (auto& l : lanes_) {
      if (l.name != lane) continue;
      for (auto& entry : l.items) {
        if (entry.first == id) {
          entry.second = std::move(item);
          return;
        }
      }
      l.items.emplace_back(id, std::move(item));
      ++size_;
      return;
    }
    lanes_.push_back(Lane{lane, {}});
    lanes_.back().items.emplace_back(id, std::move(item));
    ++size_;
  }

  /// The next item: the oldest of the lane whose turn it is (lanes in the order they first had
  /// work, the one served last goes to the back), or nothing when empty.
  std::optional<T> pop() {
    if (lanes_.empty()) return std::nullopt;
    Lane lane = std::move(lanes_.front());
    lanes_.pop_front();
    T item = std::move(lane.items.front().second);
    lane.items.pop_front();
    --size_;
    if (!lane.items.empty()) lanes_.push_back(std::move(lane));  // an empty lane is forgotten
    return item;
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  /// Lanes with work queued.
  std::size_t lanes() const { return lanes_.size(); }

 private:
  struct Lane {
    std::string name;
    std::deque<std::pair<std::string, T>> items;
  };
  std::list<Lane> lanes_;  // lanes with work, in turn order
  std::size_t size_ = 0;
};

}  // namespace crane::plan
