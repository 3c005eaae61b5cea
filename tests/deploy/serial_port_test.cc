// deploy/src/serial_port.cc: pty pair, raw serial open, line reader, full writes.
#include "autodig/deploy/serial_port.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

namespace autodig::deploy {
namespace {

double Now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

TEST(SerialPort, FdClosesOnDestructionAndMoves) {
  int raw = ::open("/dev/null", O_RDONLY);
  ASSERT_GE(raw, 0);
  {
    Fd a(raw);
    Fd b(std::move(a));
    EXPECT_FALSE(a.valid());
    EXPECT_EQ(b.get(), raw);
    EXPECT_GE(fcntl(raw, F_GETFD), 0);
  }
  EXPECT_EQ(fcntl(raw, F_GETFD), -1);
}

TEST(SerialPort, OpenSerialErrorsNameThePath) {
  try {
    OpenSerial("/nonexistent/ttyX");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyX"), std::string::npos) << e.what();
  }
  try {
    OpenSerial("/dev/null");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("not a serial port: /dev/null"), std::string::npos)
        << e.what();
  }
  PtyPair p = OpenPty();
  EXPECT_THROW(OpenSerial(p.slave_path, 12345), std::invalid_argument);
}

TEST(SerialPort, LinesSurvivePartialWritesBothWays) {
  PtyPair p = OpenPty();
  Fd client = OpenSerial(p.slave_path);
  std::string err;
  // Client -> master in fragments, CRLF, several lines in one write.
  ASSERT_TRUE(WriteAll(client.get(), "{\"a\":", 0.1, &err)) << err;
  LineReader master(p.master.get());
  std::string line;
  EXPECT_EQ(master.ReadLine(&line, 0.05), LineReader::Result::kTimeout);
  EXPECT_GT(master.pending(), 0u);
  ASSERT_TRUE(WriteAll(client.get(), "1}\r\nsecond\nthi", 0.1, &err)) << err;
  ASSERT_EQ(master.ReadLine(&line, 0.5), LineReader::Result::kLine);
  EXPECT_EQ(line, "{\"a\":1}");
  ASSERT_EQ(master.ReadLine(&line, 0.5), LineReader::Result::kLine);
  EXPECT_EQ(line, "second");
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    WriteAll(client.get(), "rd\n", 0.1, nullptr);
  });
  ASSERT_EQ(master.ReadLine(&line, 1.0), LineReader::Result::kLine);
  EXPECT_EQ(line, "third");
  late.join();
  // Master -> client: raw mode, no echo, bytes unchanged.
  ASSERT_TRUE(WriteAll(p.master.get(), "a,b\t\x01z\n", 0.1, &err)) << err;
  LineReader rc(client.get());
  ASSERT_EQ(rc.ReadLine(&line, 0.5), LineReader::Result::kLine);
  EXPECT_EQ(line, "a,b\t\x01z");
  EXPECT_EQ(master.ReadLine(&line, 0.05), LineReader::Result::kTimeout);  // no echo
}

TEST(SerialPort, ReadTimeoutIsHonoured) {
  PtyPair p = OpenPty();
  LineReader r(p.master.get());
  std::string line;
  const double t0 = Now();
  EXPECT_EQ(r.ReadLine(&line, 0.12), LineReader::Result::kTimeout);
  const double dt = Now() - t0;
  EXPECT_GE(dt, 0.11);
  EXPECT_LT(dt, 0.3);
  const double t1 = Now();
  EXPECT_EQ(r.ReadLine(&line, 0.0), LineReader::Result::kTimeout);
  EXPECT_LT(Now() - t1, 0.01);
}

TEST(SerialPort, OverlongLineIsDroppedAndReported) {
  PtyPair p = OpenPty();
  Fd client = OpenSerial(p.slave_path);
  LineReader r(p.master.get(), 64);
  ASSERT_TRUE(WriteAll(client.get(), std::string(300, 'x') + "\nok\n", 0.5, nullptr));
  std::string line;
  EXPECT_EQ(r.ReadLine(&line, 0.5), LineReader::Result::kOverflow);
  ASSERT_EQ(r.ReadLine(&line, 0.5), LineReader::Result::kLine);
  EXPECT_EQ(line, "ok");
}

TEST(SerialPort, WriteAllDeliversEverythingThroughAFullBuffer) {
  PtyPair p = OpenPty();
  Fd client = OpenSerial(p.slave_path);
  std::string data;
  for (int i = 0; i < 4000; ++i) data += "row " + std::to_string(i) + " ................\n";
  ASSERT_GT(data.size(), 64u * 1024);  // more than a pty buffer holds
  std::string got;
  std::thread reader([&] {
    LineReader r(client.get());
    std::string line;
    while (r.ReadLine(&line, 1.0) == LineReader::Result::kLine) {
      got += line + "\n";
      if (got.size() >= data.size()) break;
    }
  });
  std::string err;
  EXPECT_TRUE(WriteAll(p.master.get(), data, 5.0, &err)) << err;
  reader.join();
  EXPECT_EQ(got, data);
}

TEST(SerialPort, WriteAllTimesOutWhenNobodyReads) {
  PtyPair p = OpenPty();
  std::string err;
  EXPECT_FALSE(WriteAll(p.master.get(), std::string(1 << 20, 'x'), 0.1, &err));
  EXPECT_NE(err.find("timed out"), std::string::npos) << err;
}

}  // namespace
}  // namespace autodig::deploy
