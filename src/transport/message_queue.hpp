#pragma once
// The bounded queue behind every Subscription: filled by the transport's thread (push), drained
// by the node's loop (pop). Sized once; push and pop never allocate.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include <pamctl/transport/transport.hpp>

namespace pamctl::transport::detail {

inline std::int64_t steady_now_ns() noexcept {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

template <class Msg>
class MessageQueue {
 public:
  explicit MessageQueue(std::size_t capacity) : buf_(capacity > 0 ? capacity : 1) {}

  void push(const Msg& m) noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const std::size_t cap = buf_.size();
      if (size_ == cap) {  // drop the oldest: the newest sample matters for control
        head_ = (head_ + 1) % cap;
        --size_;
        ++health_.lost;
      }
      buf_[(head_ + size_) % cap] = m;
      ++size_;
      ++health_.received;
      health_.last_receive_ns = steady_now_ns();
    }
    cv_.notify_all();
  }

  bool pop(Msg& out) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    if (size_ == 0) return false;
    out = buf_[head_];
    head_ = (head_ + 1) % buf_.size();
    --size_;
    return true;
  }

  bool pop_latest(Msg& out) noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    if (size_ == 0) return false;
    out = buf_[(head_ + size_ - 1) % buf_.size()];
    head_ = 0;
    size_ = 0;
    return true;
  }

  bool wait(std::chrono::nanoseconds timeout) noexcept {
    std::unique_lock<std::mutex> lock(mutex_);
    if (size_ == 0 && !event_) cv_.wait_for(lock, timeout, [&] { return size_ > 0 || event_; });
    event_ = false;
    return size_ > 0;
  }

  // Peer events: update under the lock, then wake a waiting reader.
  template <class F>
  void update(F&& f) noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      f(health_);
      event_ = true;
    }
    cv_.notify_all();
  }

  StreamHealth health() const noexcept {
    std::lock_guard<std::mutex> lock(mutex_);
    return health_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Msg> buf_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  bool event_ = false;
  StreamHealth health_;
};

}  // namespace pamctl::transport::detail
