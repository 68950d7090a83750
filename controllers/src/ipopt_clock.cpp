// Ipopt's task clocks on a steady clock instead of getrusage (CMake option
// PAMCTL_IPOPT_STEADY_CLOCK, on by default).
//
// Ipopt 3.11 times each of its internal tasks with Ipopt::CpuTime() and Ipopt::SysTime(), two
// getrusage system calls per start and stop, whether or not timing statistics are printed (3.11
// has no option to switch them off). A warm MPC solve makes about 190 of them; on a virtual
// machine a system call costs microseconds, and bench_mpc measured them at about a fifth of a
// warm solve. libipopt calls both through its procedure linkage table, so these definitions,
// found first in the process's symbol lookup (this library is loaded before libipopt, which it
// links privately), replace them: CpuTime() reads std::chrono::steady_clock (the vDSO, no
// system call) and SysTime() reports no system time.
//
// What changes: Ipopt's own timing statistics and its max_cpu_time test count wall-clock time
// instead of CPU time, for every Ipopt user in the process. pamctl uses neither (the MPC's
// budget is its own steady_clock deadline, mpc.hpp). An application that relies on Ipopt's CPU
// times builds pamctl with -DPAMCTL_IPOPT_STEADY_CLOCK=OFF. Where Ipopt is linked statically or
// with -Bsymbolic the definitions are simply not used.

#include <IpUtils.hpp>
#include <chrono>

namespace Ipopt {

Number CpuTime() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Number SysTime() { return 0.0; }

}  // namespace Ipopt
