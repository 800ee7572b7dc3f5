"""Run every benchmark and print its figures (``make bench``)."""
import common
import static_bench

if __name__ == "__main__":
    common.pin_to_one_core()
    print(common.machine())
    print("\n== static solve ==")
    for r in static_bench.run():
        print(r["case"])
        for k, v in r.items():
            if k != "case":
                print(f"  {k:22s} {v:10.1f}" if isinstance(v, float) else f"  {k:22s} {v:10d}")
