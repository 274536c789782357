#pragma once
// Telemetry CSV of `snake3 run`: one row per tick (issue 5, "The loop"):
//   t,goal1..goalJ,pos1..posJ,speed1..speedJ,load1..loadJ,err1..errJ,tick_us,late_us[,extra...]
// t in s since the gait started (negative during the approach to the first pose), angles in
// rad, speeds in rad/s, loads in N·m, error bytes as integers; an empty field is a servo not
// read in that tick (round-robin feedback or a missing reply). Extra columns (TelemetryExtra)
// come after late_us, only when a backend provides them: the physics backend's
// com_x_m,com_z_m (issue 7). The columns before them never change name or order.
//
// Real-time shape: append() runs inside the tick. It formats the row with std::to_chars into a
// preallocated chunk (no allocation, no I/O); full chunks go to a writer thread through two
// single-producer/single-consumer index rings and semaphores. Rows are only ever appended whole
// to a chunk, so the file never holds a cut row. close() (also run by the destructor, so every
// exit path flushes) hands over the last partial chunk, joins the writer and closes the file.
// When the writer falls behind: `lossless` (simulated time) makes the tick wait for a free
// chunk; otherwise the row is dropped and counted, never the tick delayed.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <semaphore>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace snake3::app {

inline constexpr int kMaxJoints = 32;
inline constexpr int kMaxExtraColumns = 4;

// Columns a backend appends to every row, after late_us (sim.backend: physics: the body's CoM,
// com_x_m,com_z_m). `sample` runs inside the tick, after the feedback reads, and fills one value
// per column: it must not allocate, block or throw. No columns: no extra fields at all.
struct TelemetryExtra {
  std::vector<std::string> columns;  // at most kMaxExtraColumns
  std::function<void(std::span<double>)> sample;
  [[nodiscard]] bool empty() const { return columns.empty(); }
};

struct TelemetryRow {
  double t_s = 0;
  std::array<double, kMaxJoints> goal_rad{};
  std::array<double, kMaxJoints> pos_rad{};
  std::array<double, kMaxJoints> speed_radps{};
  std::array<double, kMaxJoints> load_nm{};
  std::array<std::uint8_t, kMaxJoints> err{};
  std::array<bool, kMaxJoints> have_feedback{};  // false: pos/speed/load/err fields left empty
  double tick_us = 0;
  double late_us = 0;
  std::array<double, kMaxExtraColumns> extra{};  // the TelemetryExtra columns, in their order
};

class TelemetryWriter {
 public:
  // Opens (truncates) `path` and writes the header. Returns nullptr and sets `error` when the
  // file cannot be opened. `joints` in 1..kMaxJoints; `extra_columns` (appended after late_us)
  // at most kMaxExtraColumns.
  static std::unique_ptr<TelemetryWriter> open(const std::string& path, int joints, bool lossless,
                                               std::string& error,
                                               const std::vector<std::string>& extra_columns = {});
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  // Inside the tick: formats and queues one row. No allocation, no I/O.
  void append(const TelemetryRow& row);
  // Flushes every queued row and closes the file. Idempotent. False when a write failed.
  bool close();

  [[nodiscard]] std::int64_t rows_written() const { return rows_; }
  [[nodiscard]] std::int64_t rows_dropped() const { return dropped_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  // The header line (without newline) for `joints` joints and the extra columns.
  static std::string header(int joints, const std::vector<std::string>& extra_columns = {});

 private:
  static constexpr std::size_t kChunkBytes = 64 * 1024;
  static constexpr int kChunks = 8;
  // Upper bound of one formatted row: 5 numeric fields a joint at <= 24 chars, the extra
  // columns at <= 24 chars, and the rest.
  static constexpr std::size_t kMaxRowBytes = kMaxJoints * 5 * 24 + kMaxExtraColumns * 24 + 96;

  struct Chunk {
    std::array<char, kChunkBytes> bytes;
    std::size_t used = 0;
  };
  // SPSC ring of chunk indices (capacity kChunks + 1 so it never fills).
  struct IndexRing {
    std::array<int, kChunks + 1> slots{};
    std::atomic<unsigned> head{0}, tail{0};
    void push(int v);
    int pop();  // caller holds a semaphore count, so never empty
  };

  TelemetryWriter(std::FILE* f, std::string path, int joints, int extra, bool lossless);
  bool take_free_chunk(bool may_wait);
  void hand_over_current();
  void writer_main();

  std::FILE* file_;
  std::string path_;
  int joints_;
  int extra_;
  bool lossless_;
  std::vector<Chunk> chunks_;
  IndexRing filled_ring_, free_ring_;
  std::counting_semaphore<kChunks + 1> filled_sem_{0}, free_sem_{0};
  int current_ = -1;
  std::int64_t rows_ = 0;
  std::int64_t dropped_ = 0;
  std::atomic<bool> write_failed_{false};
  bool closed_ = false;
  std::thread writer_;
};

}  // namespace snake3::app
