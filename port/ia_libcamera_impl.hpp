/*
 * port/ia_libcamera_impl.hpp - the parts of port/ia_libcamera.cpp that need
 * no libcamera, in a header so tests/test_libcamera_queue.cpp can test them
 * without a camera: the hand-off queue between libcamera's thread and the
 * caller's, the choice of camera, the order of pixel formats to try, and the
 * formats' fourccs (checked against libcamera's own at compile time in the
 * .cpp).  C++11 and the standard library only; internal, not installed as
 * API (not a .h, so neither installed nor in check-cxx).
 */
#ifndef IA_LIBCAMERA_IMPL_HPP
#define IA_LIBCAMERA_IMPL_HPP

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include "ia_libcamera.h"

namespace ia_lc {

/*
 * Completed items handed from a producer thread (libcamera's, through its
 * requestCompleted signal) to one consumer.  push() never blocks beyond the
 * mutex; pop() waits on a condition variable until an item, the deadline
 * (steady clock) or close().  Items pushed before close() are still popped;
 * after that pop() returns Closed at once.  The counters exist for tests
 * (waiting() lets a test close only once the consumer is asleep).
 */
template <typename T>
class HandoffQueue {
public:
    enum Result { Item, Timeout, Closed };

    void push(const T &v)
    {
        {
            std::lock_guard<std::mutex> lk(m_);
            q_.push_back(v);
            pushed_++;
        }
        cv_.notify_one();
    }

    /* timeout_ms < 0: no deadline. */
    Result pop(T *out, int timeout_ms)
    {
        std::unique_lock<std::mutex> lk(m_);
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms < 0 ? 0 : timeout_ms);
        waiting_++;
        for (;;) {
            if (!q_.empty()) {
                *out = q_.front();
                q_.pop_front();
                waiting_--;
                return Item;
            }
            if (closed_) {
                waiting_--;
                return Closed;
            }
            if (timeout_ms < 0) {
                cv_.wait(lk);
            } else if (cv_.wait_until(lk, deadline) == std::cv_status::timeout) {
                /* Last look: an item or a close that raced with the deadline. */
                if (q_.empty() && !closed_) {
                    waiting_--;
                    return Timeout;
                }
            }
        }
    }

    /* Wake every waiter; later pops drain what is left, then say Closed. */
    void close()
    {
        {
            std::lock_guard<std::mutex> lk(m_);
            closed_ = true;
        }
        cv_.notify_all();
    }

    /* Drop everything queued (the consumer is gone: close, teardown). */
    std::vector<T> drain()
    {
        std::lock_guard<std::mutex> lk(m_);
        std::vector<T> v(q_.begin(), q_.end());
        q_.clear();
        return v;
    }

    bool closed() const
    {
        std::lock_guard<std::mutex> lk(m_);
        return closed_;
    }
    std::size_t size() const
    {
        std::lock_guard<std::mutex> lk(m_);
        return q_.size();
    }
    int waiting() const
    {
        std::lock_guard<std::mutex> lk(m_);
        return waiting_;
    }
    unsigned long pushed() const
    {
        std::lock_guard<std::mutex> lk(m_);
        return pushed_;
    }

private:
    mutable std::mutex m_;
    std::condition_variable cv_;
    std::deque<T> q_;
    bool closed_ = false;
    int waiting_ = 0;
    unsigned long pushed_ = 0;
};

/* The camera to open among ids (libcamera's order): want NULL or "" is the
 * first.  -1 with *why set ("no camera found", "no camera with id X (have:
 * A, B)") when there is none. */
inline int pick_camera(const std::vector<std::string> &ids, const char *want, std::string *why)
{
    if (ids.empty()) {
        *why = "no camera found";
        return -1;
    }
    if (!want || !*want) return 0;
    for (std::size_t i = 0; i < ids.size(); i++)
        if (ids[i] == want) return (int)i;
    std::string have;
    for (std::size_t i = 0; i < ids.size(); i++) {
        if (i) have += ", ";
        have += ids[i];
    }
    *why = std::string("no camera with id ") + want + " (have: " + have + ")";
    return -1;
}

/* The formats to try, best first: those of ours the stream offers, in our
 * order of preference (ia_libcamera_format's order); when the stream
 * offers no list at all (some pipelines leave it empty), all of ours, for
 * validate() to judge. */
inline std::vector<ia_libcamera_format> format_candidates(const std::vector<ia_libcamera_format> &offered,
                                                          bool offers_none)
{
    std::vector<ia_libcamera_format> out;
    for (int f = 0; f < IA_LIBCAMERA_NFORMATS; f++) {
        bool ok = offers_none;
        for (std::size_t i = 0; !ok && i < offered.size(); i++) ok = offered[i] == f;
        if (ok) out.push_back((ia_libcamera_format)f);
    }
    return out;
}

/* libcamera's fourccs (DRM fourcc codes) for our formats. */
constexpr std::uint32_t fourcc(char a, char b, char c, char d)
{
    return (std::uint32_t)(unsigned char)a | ((std::uint32_t)(unsigned char)b << 8) |
           ((std::uint32_t)(unsigned char)c << 16) | ((std::uint32_t)(unsigned char)d << 24);
}
constexpr std::uint32_t kFourcc[IA_LIBCAMERA_NFORMATS] = {
    fourcc('Y', 'U', '1', '2'), /* YUV420 */
    fourcc('N', 'V', '1', '2'), /* NV12 */
    fourcc('N', 'V', '2', '1'), /* NV21 */
    fourcc('Y', 'V', '1', '2'), /* YVU420 */
    fourcc('Y', 'U', 'Y', 'V'), /* YUYV */
    fourcc('U', 'Y', 'V', 'Y'), /* UYVY */
    fourcc('R', '8', ' ', ' '), /* R8 (V4L2's GREY) */
};

/* Ours for a fourcc, or IA_LIBCAMERA_NFORMATS. */
inline ia_libcamera_format format_of_fourcc(std::uint32_t fc)
{
    for (int f = 0; f < IA_LIBCAMERA_NFORMATS; f++)
        if (kFourcc[f] == fc) return (ia_libcamera_format)f;
    return IA_LIBCAMERA_NFORMATS;
}

} /* namespace ia_lc */

#endif /* IA_LIBCAMERA_IMPL_HPP */
