#pragma once
// Telemetry CSV of `snake3 run`: one row per tick:
//   t,goal1..goalJ,pos1..posJ,speed1..speedJ,load1..loadJ,err1..errJ,tick_us,late_us[,extra...]
// t in s since the gait started (negative during the approach to the first pose), angles in
// rad, speeds in rad/s, loads in N·m, error bytes as integers; an empty field is a servo not
// read in that tick (round-robin feedback or a missing reply). Extra columns (TelemetryExtra)
// come after late_us, only when a backend provides them: the physics backend's
// com_x_m,com_z_m. The columns before them never change name or order.
//
// The file: opened before any servo is touched, with O_NOFOLLOW | O_CLOEXEC, mode 0644; a
// symbolic link or anything but a regular file is refused ("-" is stdout, whatever it is). It is
// truncated only once it is known to be none of the run's inputs (the configuration, a hard
// link to it, the --sim-chain file: compared by device and inode) and once this run holds its
// lock (flock, exclusive, for as long as the writer lives): a second run given the same file
// is refused, naming the PID of the run that writes it.
//
// Real-time shape: append() runs inside the tick. It formats the row with std::to_chars into a
// preallocated chunk (no allocation, no I/O); chunks go to a writer thread through two
// single-producer/single-consumer index rings and semaphores, when full or when the loop hands
// over a batch (flush_batch(), every 100 ms of the run). Rows are only ever appended whole to a
// chunk and each chunk is one write(2), so the file never holds a cut row and a SIGKILL loses
// at most the rows of the batch not yet handed over. A failed write is latched (failed()) and
// the rows counted as written are those whose bytes reached the file. close() (also run by the
// destructor, so every exit path flushes) hands over the last partial chunk, joins the writer
// and closes the file. When the writer falls behind: `lossless` (simulated time) makes the tick
// wait for a free chunk; otherwise the row is dropped and counted, never the tick delayed.
#include <array>
#include <atomic>
#include <cstdint>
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

// An input file of the run the telemetry must not overwrite: `what` names it in the refusal
// ("the configuration (--config)").
struct TelemetryInput {
  std::string what;
  std::string path;
};

class TelemetryWriter {
 public:
  // Opens (truncates) `path` ("-": stdout) and writes the header. Returns nullptr and sets
  // `error` when the file cannot be opened or is not a regular file. `joints` in
  // 1..kMaxJoints; `extra_columns` (appended after late_us) at most kMaxExtraColumns.
  // Refused as well: a file that is one of `inputs` (nothing is written to it), a file another
  // process holds the lock of.
  static std::unique_ptr<TelemetryWriter> open(const std::string& path, int joints, bool lossless,
                                               std::string& error,
                                               const std::vector<std::string>& extra_columns = {},
                                               const std::vector<TelemetryInput>& inputs = {});
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  // Inside the tick: formats and queues one row. No allocation, no I/O.
  void append(const TelemetryRow& row);
  // Inside the tick: hands the rows appended so far to the writer as one write(2). No
  // allocation, no I/O (with `lossless`, it may wait for the writer).
  void flush_batch();
  // A write failed (latched): the disk is full, the file too big, the device gone.
  [[nodiscard]] bool failed() const { return write_failed_.load(std::memory_order_relaxed); }
  // The errno of the failed write (0: none).
  [[nodiscard]] int write_errno() const { return write_errno_.load(std::memory_order_relaxed); }
  // Flushes every queued row and closes the file. Idempotent. False when a write failed.
  bool close();

  // Rows that reached the file (all of them once close() succeeded).
  [[nodiscard]] std::int64_t rows_written() const {
    return rows_written_.load(std::memory_order_relaxed);
  }
  // Rows appended (formatted) by the loop.
  [[nodiscard]] std::int64_t rows_appended() const { return rows_; }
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
    std::int64_t rows = 0;
  };
  // SPSC ring of chunk indices (capacity kChunks + 1 so it never fills).
  struct IndexRing {
    std::array<int, kChunks + 1> slots{};
    std::atomic<unsigned> head{0}, tail{0};
    void push(int v);
    int pop();  // caller holds a semaphore count, so never empty
  };

  TelemetryWriter(int fd, bool owns_fd, std::string path, int joints, int extra, bool lossless);
  // write(2) of the whole buffer (again after EINTR or a short write); the bytes written.
  std::size_t write_all(const char* data, std::size_t size);
  bool take_free_chunk(bool may_wait);
  void hand_over_current();
  void writer_main();

  int fd_;
  bool owns_fd_;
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
  std::atomic<int> write_errno_{0};
  // 32 bits: the ARM920T has no lock-free 64-bit atomic (it would need libatomic). At the
  // loop's highest rate (1 kHz) it wraps after 49 days, hundreds of GB of telemetry.
  std::atomic<std::uint32_t> rows_written_{0};
  std::uint64_t file_bytes_ = 0;  // the header and the whole rows in the file (writer thread)
  bool closed_ = false;
  std::thread writer_;
};

}  // namespace snake3::app
