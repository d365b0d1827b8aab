// The test binary's main: doctest's, plus a guard that makes a run fail when its filters select
// no test case. CTest runs each case as `ntraycer_tests --test-case=NAME`; a name that CTest
// splits or mangles (a ';' is a CMake list separator) would otherwise select nothing and pass.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <atomic>
#include <cstdio>
#include <cstring>

namespace {

std::atomic<int> g_cases_started{0};

/// Counts the test cases that start.
struct CaseCounter : doctest::IReporter {
    explicit CaseCounter(const doctest::ContextOptions&) {}
    void report_query(const doctest::QueryData&) override {}
    void test_run_start() override {}
    void test_run_end(const doctest::TestRunStats&) override {}
    void test_case_start(const doctest::TestCaseData&) override { ++g_cases_started; }
    void test_case_reenter(const doctest::TestCaseData&) override {}
    void test_case_end(const doctest::CurrentTestCaseStats&) override {}
    void test_case_exception(const doctest::TestCaseException&) override {}
    void subcase_start(const doctest::SubcaseSignature&) override {}
    void subcase_end() override {}
    void log_assert(const doctest::AssertData&) override {}
    void log_message(const doctest::MessageData&) override {}
    void test_case_skipped(const doctest::TestCaseData&) override {}
};

}  // namespace

REGISTER_LISTENER("case_counter", 1, CaseCounter);

int main(int argc, char** argv) {
    doctest::Context context(argc, argv);
    const int rc = context.run();
    if (context.shouldExit()) return rc;  // --help, --list-test-cases, ...
    bool filtered = false;
    for (int i = 1; i < argc; ++i)
        filtered = filtered || std::strncmp(argv[i], "--test-case=", 12) == 0 ||
                   std::strncmp(argv[i], "-tc=", 4) == 0;
    if (filtered && g_cases_started.load() == 0) {
        std::fprintf(stderr,
                     "ntraycer_tests: the filter selected no test case (a test name with a ';' "
                     "or another character that CTest splits?)\n");
        return rc == 0 ? 4 : rc;
    }
    return rc;
}
