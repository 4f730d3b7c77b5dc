#include "pipeline/ProgressBar.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unistd.h>

namespace handvdb {

ProgressBar::ProgressBar(int total, bool enabled)
    : total_(total), visible_(enabled && total > 0 && isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()), lastDoneTime_(start_) {}

ProgressBar::~ProgressBar() {
    finish();
}

void ProgressBar::update(int done, const std::string& what) {
    if (!visible_) return;
    const auto now = std::chrono::steady_clock::now();
    if (done != lastDone_) {
        lastDone_ = done;
        lastDoneTime_ = now;
    }
    auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    const double perItem = done > 0 ? seconds(start_, lastDoneTime_) / done : -1.0;
    const double left =
        done > 0 ? std::max(0.0, perItem * (total_ - done) - seconds(lastDoneTime_, now)) : -1.0;
    constexpr int width = 24;
    const int filled = total_ > 0 ? width * done / total_ : 0;
    std::string bar(size_t(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K[%s] %d/%d %s, %s left", bar.c_str(), done, total_, what.c_str(),
                 formatDuration(left).c_str());
    std::fflush(stderr);
}

void ProgressBar::finish() {
    if (!visible_) return;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    visible_ = false;
}

std::string formatDuration(double seconds) {
    if (!(seconds >= 0) || !std::isfinite(seconds)) return "--:--";
    const long s = std::lround(seconds);
    char buf[32];
    if (s >= 3600)
        std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
    return buf;
}

} // namespace handvdb
