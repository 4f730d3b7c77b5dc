#pragma once
/// @file ProgressBar.h
/// @brief A one-line progress bar on stderr for long runs over many items (frames): the item being
/// worked on, how many are done and an estimate of the time left. Drawn only when stderr is a
/// terminal, so logs and pipes stay clean.

#include <chrono>
#include <string>

namespace handvdb {

class ProgressBar {
  public:
    /// @brief total items; enabled false (or stderr not a terminal) makes every call a no-op.
    ProgressBar(int total, bool enabled);
    ~ProgressBar();
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    /// @brief Redraws the bar: done items finished, now working on `what` (e.g. "frame 7: bone").
    /// The time left is the mean time per finished item times the items left, less the time
    /// already spent on the current item.
    void update(int done, const std::string& what);
    /// @brief Clears the bar's line (also done by the destructor).
    void finish();
    bool visible() const { return visible_; }

  private:
    int total_;
    bool visible_;
    std::chrono::steady_clock::time_point start_;
    int lastDone_ = 0; ///< items finished at lastDoneTime_
    std::chrono::steady_clock::time_point lastDoneTime_;
};

/// @brief "1:05" for 65 seconds, "1:02:03" past an hour; "--:--" when unknown (negative).
std::string formatDuration(double seconds);

} // namespace handvdb
