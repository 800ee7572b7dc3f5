"""Run every benchmark and print its figures (``make bench``)."""
import airload_bench
import common
import publish_bench
import static_bench
import time_bench

if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    print("\n== static solve ==")
    common.print_rows(static_bench.run())
    common.print_rows(static_bench.run_rotor())
    print("\n== time stepping ==")
    common.print_rows(time_bench.run_rotor())
    common.print_values(time_bench.run_parts())
    common.print_rows(time_bench.run_scaling())
    print("\n== publish cycle (serialisation) ==")
    for label, values in publish_bench.run().items():
        print(label)
        common.print_values(values)
    print("\n== airloads over topics (decode, interpolate) ==")
    common.print_values(airload_bench.run())
