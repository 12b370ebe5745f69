"""`python -m acw.link.dump FILE.tlog [mavlogdump options]`: pymavlink's mavlogdump, decoding
the acw messages (plain mavlogdump shows them as UNKNOWN_46xxx)."""

from acw.link.tlog import main

if __name__ == "__main__":
    main()
