"""Run every benchmark and print its figures (``make bench``)."""
import common
import static_bench

if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    print("\n== static solve ==")
    static_bench.print_rows(static_bench.run())
    static_bench.print_rows(static_bench.run_rotor())
