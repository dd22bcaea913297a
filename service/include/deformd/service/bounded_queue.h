// A bounded, thread-safe FIFO between a producer that must never block (a DDS listener callback)
// and a consumer thread that deformd owns. Listeners only push; all work happens on the consumer.
// It never grows past its capacity: a full queue either refuses the new item or drops the oldest.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace deformd::service {

template <typename T>
class BoundedQueue {
 public:
  /// @pre capacity > 0.  @throws std::invalid_argument when capacity is 0.
  explicit BoundedQueue(std::size_t capacity) : capacity_(capacity) {
    if (capacity_ == 0) {
      throw std::invalid_argument("BoundedQueue: capacity must be at least 1");
    }
  }

  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  /// Appends `item` unless the queue is full or closed. Never blocks.
  /// @return false when the item was not queued.
  bool TryPush(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_ || items_.size() >= capacity_) {
        ++refused_;
        return false;
      }
      items_.push_back(std::move(item));
    }
    not_empty_.notify_one();
    return true;
  }

  /// Appends `item`, dropping the oldest one when full (for "latest wins" streams such as maps).
  /// Never blocks. @return false when the queue is closed.
  bool PushDropOldest(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) {
        ++refused_;
        return false;
      }
      if (items_.size() >= capacity_) {
        items_.pop_front();
        ++dropped_;
      }
      items_.push_back(std::move(item));
    }
    not_empty_.notify_one();
    return true;
  }

  /// Waits up to `timeout` for an item. Returns nothing on timeout, or once the queue is closed
  /// and drained.
  template <typename Rep, typename Period>
  std::optional<T> PopFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait_for(lock, timeout, [this] { return closed_ || !items_.empty(); });
    return PopLocked();
  }

  /// Waits until an item arrives or the queue is closed and drained (then returns nothing).
  std::optional<T> Pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait(lock, [this] { return closed_ || !items_.empty(); });
    return PopLocked();
  }

  /// Returns the oldest item at once, or nothing when empty.
  std::optional<T> TryPop() {
    std::lock_guard<std::mutex> lock(mutex_);
    return PopLocked();
  }

  /// Removes every item for which `expired(item)` is true, oldest first, and returns them; the
  /// others keep their order. Never blocks on an empty queue; works on a closed one too.
  template <typename Predicate>
  std::vector<T> TakeIf(Predicate expired) {
    std::vector<T> taken;
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto it = items_.begin(); it != items_.end();) {
      if (expired(*it)) {
        taken.push_back(std::move(*it));
        it = items_.erase(it);
      } else {
        ++it;
      }
    }
    return taken;
  }

  /// After Close, pushes are refused and pops drain what is left, then return nothing at once.
  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    not_empty_.notify_all();
  }

  std::size_t capacity() const { return capacity_; }
  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }
  /// Items refused by TryPush (full or closed) or by PushDropOldest (closed).
  std::size_t refused() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return refused_;
  }
  /// Items dropped by PushDropOldest to make room.
  std::size_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }

 private:
  std::optional<T> PopLocked() {
    if (items_.empty()) {
      return std::nullopt;
    }
    std::optional<T> item(std::move(items_.front()));
    items_.pop_front();
    return item;
  }

  const std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::deque<T> items_;
  bool closed_ = false;
  std::size_t refused_ = 0;
  std::size_t dropped_ = 0;
};

}  // namespace deformd::service
