"""Run every benchmark and print its figures (``make bench``)."""
import common
import static_bench
import time_bench

if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    print("\n== static solve ==")
    static_bench.print_rows(static_bench.run())
    static_bench.print_rows(static_bench.run_rotor())
    print("\n== time stepping ==")
    time_bench.print_rows(time_bench.run_rotor())
    for k, v in time_bench.run_parts().items():
        print(f"  {k:26s} {v:12.2f}" if isinstance(v, float) else f"  {k:26s} {v:12d}")
    time_bench.print_rows(time_bench.run_scaling())
